/*
 * Thin C shim between trgail's Rust wrapper and Debian's libmujoco 2.2.2.
 *
 * Why a shim: mjModel and mjData are large structs whose layout we do not
 * want to mirror in Rust. The shim exposes the handful of sizes and array
 * pointers the project needs as two small POD structs, and wraps every
 * MuJoCo call that can raise mju_error in a setjmp guard, so a MuJoCo error
 * becomes a return code plus a message instead of MuJoCo's default
 * "Press Enter to exit" + exit(1).
 *
 * Error protocol: a guarded function returns 0 on success and -1 on error;
 * trg_last_error() then returns the message (thread-local). Warnings are
 * copied into a thread-local buffer that trg_take_warning() drains.
 */
#include <mujoco/mujoco.h>
#include <setjmp.h>
#include <stdlib.h>
#include <string.h>

static _Thread_local jmp_buf *trg_jmp = NULL;
static _Thread_local char trg_err[1024];
static _Thread_local char trg_warn[1024];
static _Thread_local int trg_has_warn = 0;

static void trg_copy(char *dst, size_t n, const char *src) {
  strncpy(dst, src ? src : "", n - 1);
  dst[n - 1] = 0;
}

static void trg_error_handler(const char *msg) {
  trg_copy(trg_err, sizeof trg_err, msg);
  if (trg_jmp) {
    longjmp(*trg_jmp, 1);
  }
  /* Unreachable by construction: every entry point that can reach
   * mju_error is guarded. Returning into MuJoCo after an error is not
   * safe, so stop here rather than corrupt memory. */
  abort();
}

static void trg_warning_handler(const char *msg) {
  trg_copy(trg_warn, sizeof trg_warn, msg);
  trg_has_warn = 1;
}

void trg_install_handlers(void) {
  mju_user_error = trg_error_handler;
  mju_user_warning = trg_warning_handler;
}

const char *trg_last_error(void) { return trg_err; }

int trg_take_warning(char *buf, int n) {
  if (!trg_has_warn || n <= 0) return 0;
  trg_copy(buf, (size_t)n, trg_warn);
  trg_has_warn = 0;
  return 1;
}

/* Run BODY with mju_error redirected to a longjmp back here. */
#define TRG_GUARD(BODY)                                                       \
  do {                                                                        \
    jmp_buf jb;                                                               \
    jmp_buf *prev = trg_jmp;                                                  \
    trg_jmp = &jb;                                                            \
    if (setjmp(jb) == 0) {                                                    \
      BODY;                                                                   \
      trg_jmp = prev;                                                         \
      return 0;                                                               \
    }                                                                         \
    trg_jmp = prev;                                                           \
    return -1;                                                                \
  } while (0)

int trg_load_xml_file(const char *path, char *err, int errlen, mjModel **out) {
  *out = NULL;
  TRG_GUARD(*out = mj_loadXML(path, NULL, err, errlen));
}

int trg_load_xml_string(const char *name, const char *xml, int len, char *err,
                        int errlen, mjModel **out) {
  *out = NULL;
  /* mjVFS is ~2 MB: never on the stack. */
  mjVFS *vfs = (mjVFS *)malloc(sizeof(mjVFS));
  if (!vfs) {
    trg_copy(err, (size_t)errlen, "out of memory allocating the MuJoCo VFS");
    return 0;
  }
  mj_defaultVFS(vfs);
  int rc = mj_makeEmptyFileVFS(vfs, name, len);
  if (rc != 0) {
    trg_copy(err, (size_t)errlen, "could not create the in-memory model file");
    free(vfs);
    return 0;
  }
  int idx = mj_findFileVFS(vfs, name);
  memcpy(vfs->filedata[idx], xml, (size_t)len);
  int status;
  {
    jmp_buf jb;
    jmp_buf *prev = trg_jmp;
    trg_jmp = &jb;
    if (setjmp(jb) == 0) {
      *out = mj_loadXML(name, vfs, err, errlen);
      status = 0;
    } else {
      status = -1;
    }
    trg_jmp = prev;
  }
  mj_deleteVFS(vfs);
  free(vfs);
  return status;
}

void trg_delete_model(mjModel *m) { mj_deleteModel(m); }

int trg_make_data(const mjModel *m, mjData **out) {
  *out = NULL;
  TRG_GUARD(*out = mj_makeData(m));
}

void trg_delete_data(mjData *d) { mj_deleteData(d); }

int trg_step(const mjModel *m, mjData *d, int nstep) {
  TRG_GUARD(for (int i = 0; i < nstep; i++) mj_step(m, d));
}

int trg_forward(const mjModel *m, mjData *d) { TRG_GUARD(mj_forward(m, d)); }

int trg_kinematics(const mjModel *m, mjData *d) {
  TRG_GUARD(mj_kinematics(m, d));
}

int trg_reset(const mjModel *m, mjData *d) { TRG_GUARD(mj_resetData(m, d)); }

int trg_name2id(const mjModel *m, int type, const char *name) {
  return mj_name2id(m, type, name);
}

/* Sizes and read-only array pointers of a model (owned by the model). */
typedef struct {
  int nq, nv, nu, nbody, njnt, ngeom, nmocap;
  double timestep;
  const double *gravity;             /* 3 */
  const double *actuator_ctrlrange;  /* nu x 2 */
  const unsigned char *actuator_ctrllimited; /* nu */
  const int *actuator_trnid;         /* nu x 2 */
  const int *jnt_type;               /* njnt */
  const int *jnt_qposadr;            /* njnt */
  const int *jnt_dofadr;             /* njnt */
  const int *jnt_bodyid;             /* njnt */
  const unsigned char *jnt_limited;  /* njnt */
  const double *jnt_range;           /* njnt x 2 */
  const int *body_mocapid;           /* nbody */
  const int *body_jntnum;            /* nbody */
  const int *body_jntadr;            /* nbody */
  const double *body_mass;           /* nbody */
  const int *geom_bodyid;            /* ngeom */
} TrgModelInfo;

void trg_model_info(const mjModel *m, TrgModelInfo *o) {
  o->nq = m->nq;
  o->nv = m->nv;
  o->nu = m->nu;
  o->nbody = m->nbody;
  o->njnt = m->njnt;
  o->ngeom = m->ngeom;
  o->nmocap = m->nmocap;
  o->timestep = m->opt.timestep;
  o->gravity = m->opt.gravity;
  o->actuator_ctrlrange = m->actuator_ctrlrange;
  o->actuator_ctrllimited = m->actuator_ctrllimited;
  o->actuator_trnid = m->actuator_trnid;
  o->jnt_type = m->jnt_type;
  o->jnt_qposadr = m->jnt_qposadr;
  o->jnt_dofadr = m->jnt_dofadr;
  o->jnt_bodyid = m->jnt_bodyid;
  o->jnt_limited = m->jnt_limited;
  o->jnt_range = m->jnt_range;
  o->body_mocapid = m->body_mocapid;
  o->body_jntnum = m->body_jntnum;
  o->body_jntadr = m->body_jntadr;
  o->body_mass = m->body_mass;
  o->geom_bodyid = m->geom_bodyid;
}

/* Mutable state arrays of one mjData (owned by the data, stable for its life). */
typedef struct {
  double *qpos, *qvel, *ctrl, *xpos, *mocap_pos, *mocap_quat;
} TrgDataPtrs;

void trg_data_ptrs(mjData *d, TrgDataPtrs *o) {
  o->qpos = d->qpos;
  o->qvel = d->qvel;
  o->ctrl = d->ctrl;
  o->xpos = d->xpos;
  o->mocap_pos = d->mocap_pos;
  o->mocap_quat = d->mocap_quat;
}

/* 1 if the current contact list holds a contact between geoms g1 and g2. */
int trg_has_contact(const mjData *d, int g1, int g2) {
  for (int i = 0; i < d->ncon; i++) {
    int a = d->contact[i].geom1, b = d->contact[i].geom2;
    if ((a == g1 && b == g2) || (a == g2 && b == g1)) return 1;
  }
  return 0;
}

int trg_ncon(const mjData *d) { return d->ncon; }

/* Total count of MuJoCo warnings (bad qpos/qvel/qacc, full buffers, ...). */
int trg_warning_total(const mjData *d) {
  int n = 0;
  for (int i = 0; i < mjNWARNING; i++) n += d->warning[i].number;
  return n;
}
