//! Mutual TLS for zenoh links: the files of a certificate directory (made by `trgail certs`)
//! and the zenoh settings that use them.
//!
//! A directory holds the CA (`ca.pem`, and `ca.key` to sign more certificates) and one
//! certificate per identity (`<name>.pem`, `<name>.key`). Every role presents its own
//! certificate; the router's access control names roles by their certificates' common names.

use anyhow::{bail, Context};
use std::path::{Path, PathBuf};

/// The CA certificate's file name in a certificate directory.
pub const CA_CERT: &str = "ca.pem";

/// The CA private key's file name in a certificate directory.
pub const CA_KEY: &str = "ca.key";

/// Identities `trgail certs` makes a certificate for: one per role. Each certificate's
/// common name is the identity, which is what the access-control rules match.
pub const IDENTITIES: [&str; 6] = ["router", "learner", "discriminator", "expert-stream", "actor", "recorder"];

/// The certificate file of `identity` in `dir`.
pub fn cert_path(dir: &Path, identity: &str) -> PathBuf {
    dir.join(format!("{identity}.pem"))
}

/// The private key file of `identity` in `dir`.
pub fn key_path(dir: &Path, identity: &str) -> PathBuf {
    dir.join(format!("{identity}.key"))
}

/// The files one role presents and trusts.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TlsFiles {
    /// The CA every peer's certificate must chain to.
    pub ca: PathBuf,
    /// This role's certificate.
    pub cert: PathBuf,
    /// This role's private key.
    pub key: PathBuf,
}

impl TlsFiles {
    /// The files of `identity` in `dir`; fails, naming what is missing and how to make it,
    /// when a file is not there.
    pub fn in_dir(dir: &Path, identity: &str) -> anyhow::Result<TlsFiles> {
        if !dir.is_dir() {
            bail!("--tls {}: no such directory (make one with `trgail certs --out {}`)", dir.display(), dir.display());
        }
        let files = TlsFiles { ca: dir.join(CA_CERT), cert: cert_path(dir, identity), key: key_path(dir, identity) };
        for f in [&files.ca, &files.cert, &files.key] {
            if !f.is_file() {
                bail!(
                    "--tls {}: {} is missing (certificates for {} are made by `trgail certs --out {}`; \
                     --tls-identity picks another one)",
                    dir.display(),
                    f.display(),
                    IDENTITIES.join(", "),
                    dir.display()
                );
            }
        }
        Ok(files)
    }

    /// Sets zenoh's TLS link settings: mutual TLS, this role's certificate on both listening
    /// and connecting links, the CA as the only root, and the peer's name checked on connect.
    pub fn apply(&self, c: &mut zenoh::Config) -> anyhow::Result<()> {
        let path = |p: &Path| -> anyhow::Result<String> {
            let abs = std::fs::canonicalize(p).with_context(|| format!("{}", p.display()))?;
            serde_json::to_string(&abs.to_string_lossy()).context("certificate path")
        };
        let (ca, cert, key) = (path(&self.ca)?, path(&self.cert)?, path(&self.key)?);
        let settings = [
            ("root_ca_certificate", ca),
            ("listen_certificate", cert.clone()),
            ("listen_private_key", key.clone()),
            ("connect_certificate", cert),
            ("connect_private_key", key),
            ("enable_mtls", "true".to_string()),
            ("verify_name_on_connect", "true".to_string()),
        ];
        for (key, value) in settings {
            let full = format!("transport/link/tls/{key}");
            c.insert_json5(&full, &value).map_err(|e| anyhow::anyhow!("zenoh config {full}: {e}"))?;
        }
        Ok(())
    }
}

/// The endpoint scheme for mutual TLS: QUIC (TLS 1.3 inside QUIC, over UDP).
///
/// Not `tls/`: zenoh 1.10's TLS-over-TCP link hands one rustls connection to its reading and
/// its writing task at once (eclipse-zenoh/zenoh#2557, open in 1.10.2, the latest release).
/// rustls does not allow that: while the reader processes records, the writer sees a
/// half-replaced connection state, and a router under two-way traffic aborted on an
/// allocation of a pointer-sized length (CI, `secure_compose_up_trains_over_mutual_tls`).
/// QUIC's link keeps separate send and receive streams, each used by one task.
pub const SECURE_SCHEME: &str = "quic";

/// Whether `endpoint` is on [`SECURE_SCHEME`].
pub fn is_secure(endpoint: &str) -> bool {
    endpoint.strip_prefix(SECURE_SCHEME).is_some_and(|rest| rest.starts_with('/'))
}

/// The address of `endpoint` if it is on zenoh's TLS-over-TCP link (`tls/`), which trgail
/// refuses.
pub fn tcp_tls_address(endpoint: &str) -> Option<&str> {
    endpoint.strip_prefix("tls/")
}

/// Checks that every endpoint matches the security setting: all `quic/` with TLS on, none
/// `quic/` or `tls/` without it; `tls/` is refused with TLS on, with the reason and the fix.
pub fn check_endpoints(endpoints: &[String], tls: bool) -> anyhow::Result<()> {
    for e in endpoints {
        let (secure, tcp_tls) = (is_secure(e), tcp_tls_address(e));
        if let (true, Some(address)) = (tls, tcp_tls) {
            bail!(
                "endpoint {e:?}: zenoh 1.10's tls/ link is unsound under two-way traffic (it can corrupt \
                 memory: eclipse-zenoh/zenoh#2557); use {SECURE_SCHEME}/{address}, the same certificates over QUIC"
            );
        }
        if tls && !secure {
            bail!("endpoint {e:?} is not TLS, yet --tls is set: use {SECURE_SCHEME}/HOST:PORT (plain links are refused by a TLS router anyway)");
        }
        if !tls && (secure || tcp_tls.is_some()) {
            bail!("endpoint {e:?} needs certificates: pass --tls DIR (made by `trgail certs --out DIR`)");
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn missing_files_are_named_with_the_fix() {
        let dir = std::env::temp_dir().join(format!("trgail-tls-missing-{}", std::process::id()));
        let err = TlsFiles::in_dir(&dir, "learner").unwrap_err().to_string();
        assert!(err.contains("no such directory") && err.contains("trgail certs"), "{err}");
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join(CA_CERT), "x").unwrap();
        let err = TlsFiles::in_dir(&dir, "learner").unwrap_err().to_string();
        assert!(err.contains("learner.pem is missing"), "{err}");
        std::fs::write(cert_path(&dir, "learner"), "x").unwrap();
        std::fs::write(key_path(&dir, "learner"), "x").unwrap();
        let files = TlsFiles::in_dir(&dir, "learner").unwrap();
        let mut c = zenoh::Config::default();
        files.apply(&mut c).unwrap();
        assert_eq!(c.get_json("transport/link/tls/enable_mtls").unwrap(), "true");
        assert!(c.get_json("transport/link/tls/connect_certificate").unwrap().ends_with("learner.pem\""));
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn endpoints_must_match_the_security_setting() {
        let quic = vec!["quic/127.0.0.1:7447".to_string()];
        let tls = vec!["tls/127.0.0.1:7447".to_string()];
        let tcp = vec!["tcp/127.0.0.1:7447".to_string()];
        check_endpoints(&quic, true).unwrap();
        check_endpoints(&tcp, false).unwrap();
        assert!(check_endpoints(&tcp, true).unwrap_err().to_string().contains("not TLS"));
        let err = check_endpoints(&tls, true).unwrap_err().to_string();
        assert!(err.contains("zenoh#2557") && err.contains("use quic/127.0.0.1:7447"), "{err}");
        for e in [&quic, &tls] {
            assert!(check_endpoints(e, false).unwrap_err().to_string().contains("--tls DIR"));
        }
    }
}
