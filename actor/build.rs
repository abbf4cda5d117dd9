//! Builds the C shim over Debian's libmujoco 2.2.2 and links `-lmujoco`.
//! See `src/mujoco/mod.rs` for why a shim rather than bindgen.

fn main() {
    println!("cargo:rerun-if-changed=csrc/shim.c");
    let header = std::path::Path::new("/usr/include/mujoco/mujoco.h");
    if !header.exists() {
        println!(
            "cargo:warning=MuJoCo header not found at {}; run `bash deploy/setup.sh` (installs libmujoco-dev)",
            header.display()
        );
    }
    cc::Build::new()
        .file("csrc/shim.c")
        .flag_if_supported("-std=c11")
        .opt_level(2)
        .warnings(true)
        .compile("trgail_mujoco_shim");
    println!("cargo:rustc-link-lib=mujoco");
}
