//! `trgail certs`: a CA and one certificate per role, for mutual TLS and access control.

use crate::cli::CertsArgs;
use crate::transport::tls::{cert_path, key_path, CA_CERT, CA_KEY, IDENTITIES};
use anyhow::{bail, Context};
use rcgen::{
    BasicConstraints, CertificateParams, DistinguishedName, DnType, ExtendedKeyUsagePurpose, IsCa, Issuer, KeyPair,
    KeyUsagePurpose,
};
use std::path::{Path, PathBuf};
use time::{Duration, OffsetDateTime};

/// Names every certificate holds besides `--san`: a role reached on this machine or by its
/// compose service name passes the name check.
const LOCAL_NAMES: [&str; 3] = ["localhost", "127.0.0.1", "::1"];

/// Writes the CA and the role certificates into `--out`.
pub fn run(args: &CertsArgs) -> anyhow::Result<()> {
    let out = &args.out;
    let files = all_files(out);
    let present: Vec<&PathBuf> = files.iter().filter(|f| f.exists()).collect();
    if !args.force && present.len() == files.len() {
        println!("{}: a complete set of certificates is already there (--force makes new ones)", out.display());
        return Ok(());
    }
    if !args.force && !present.is_empty() {
        bail!(
            "{} holds some certificate files but not all (e.g. {}): pass --force to replace them all",
            out.display(),
            present[0].display()
        );
    }
    std::fs::create_dir_all(out).with_context(|| format!("create {}", out.display()))?;
    let made = make(out, &args.san, args.days)?;
    for (name, path) in made {
        println!("{name:>14}  {}", path.display());
    }
    println!(
        "mutual TLS: pass --tls {} to every role (endpoints quic/HOST:PORT); keep {} secret",
        out.display(),
        out.join(CA_KEY).display()
    );
    Ok(())
}

/// Every file `trgail certs` writes into `dir`.
fn all_files(dir: &Path) -> Vec<PathBuf> {
    let mut v = vec![dir.join(CA_CERT), dir.join(CA_KEY)];
    for id in IDENTITIES {
        v.push(cert_path(dir, id));
        v.push(key_path(dir, id));
    }
    v
}

/// Makes the CA and a certificate per identity, valid for `days`, each naming itself, the
/// local names and `sans`. Returns `(identity, certificate file)` in order.
fn make(dir: &Path, sans: &[String], days: u32) -> anyhow::Result<Vec<(String, PathBuf)>> {
    let now = OffsetDateTime::now_utc();
    let (not_before, not_after) = (now - Duration::hours(1), now + Duration::days(i64::from(days)));
    let ca_key = KeyPair::generate().context("generate the CA key")?;
    let mut ca = CertificateParams::default();
    ca.distinguished_name = name("trgail CA");
    ca.is_ca = IsCa::Ca(BasicConstraints::Constrained(0));
    ca.key_usages = vec![KeyUsagePurpose::KeyCertSign, KeyUsagePurpose::CrlSign, KeyUsagePurpose::DigitalSignature];
    (ca.not_before, ca.not_after) = (not_before, not_after);
    let ca_cert = ca.self_signed(&ca_key).context("sign the CA certificate")?;
    write(&dir.join(CA_CERT), &ca_cert.pem(), false)?;
    write(&dir.join(CA_KEY), &ca_key.serialize_pem(), true)?;
    let issuer = Issuer::new(ca, ca_key);
    let mut made = vec![("CA".to_string(), dir.join(CA_CERT))];
    for id in IDENTITIES {
        let mut names = vec![id.to_string()];
        names.extend(LOCAL_NAMES.iter().map(|s| s.to_string()));
        names.extend(sans.iter().cloned());
        names.dedup();
        let mut p = CertificateParams::new(names).with_context(|| format!("the names of {id}'s certificate (--san)"))?;
        p.distinguished_name = name(id);
        p.key_usages = vec![KeyUsagePurpose::DigitalSignature, KeyUsagePurpose::KeyEncipherment];
        p.extended_key_usages = vec![ExtendedKeyUsagePurpose::ServerAuth, ExtendedKeyUsagePurpose::ClientAuth];
        (p.not_before, p.not_after) = (not_before, not_after);
        let key = KeyPair::generate().with_context(|| format!("generate {id}'s key"))?;
        let cert = p.signed_by(&key, &issuer).with_context(|| format!("sign {id}'s certificate"))?;
        write(&cert_path(dir, id), &cert.pem(), false)?;
        write(&key_path(dir, id), &key.serialize_pem(), true)?;
        made.push((id.to_string(), cert_path(dir, id)));
    }
    Ok(made)
}

/// A distinguished name with just a common name.
fn name(common_name: &str) -> DistinguishedName {
    let mut dn = DistinguishedName::new();
    dn.push(DnType::CommonName, common_name);
    dn
}

/// Writes `text` to `path`; a secret is readable by its owner only.
fn write(path: &Path, text: &str, secret: bool) -> anyhow::Result<()> {
    use std::io::Write;
    use std::os::unix::fs::OpenOptionsExt;
    let mode = if secret { 0o600 } else { 0o644 };
    let mut f = std::fs::OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(true)
        .mode(mode)
        .open(path)
        .with_context(|| format!("write {}", path.display()))?;
    f.write_all(text.as_bytes()).with_context(|| format!("write {}", path.display()))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn makes_a_ca_and_a_certificate_per_role_and_keeps_a_complete_set() {
        let dir = std::env::temp_dir().join(format!("trgail-certs-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let args = CertsArgs { out: dir.clone(), san: vec!["learner.example".into()], days: 30, force: false };
        run(&args).unwrap();
        for f in all_files(&dir) {
            let text = std::fs::read_to_string(&f).unwrap();
            assert!(text.starts_with("-----BEGIN"), "{}", f.display());
        }
        use std::os::unix::fs::PermissionsExt;
        let mode = std::fs::metadata(key_path(&dir, "learner")).unwrap().permissions().mode();
        assert_eq!(mode & 0o777, 0o600);
        // A complete set is kept; a partial one is refused without --force.
        let before = std::fs::read(cert_path(&dir, "actor")).unwrap();
        run(&args).unwrap();
        assert_eq!(std::fs::read(cert_path(&dir, "actor")).unwrap(), before);
        std::fs::remove_file(key_path(&dir, "router")).unwrap();
        assert!(run(&args).unwrap_err().to_string().contains("--force"));
        run(&CertsArgs { force: true, ..args }).unwrap();
        assert_ne!(std::fs::read(cert_path(&dir, "actor")).unwrap(), before);
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn a_bad_name_is_refused_clearly() {
        let dir = std::env::temp_dir().join(format!("trgail-certs-bad-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let err = make(&dir, &["café.example".into()], 1).map(|_| ()).unwrap_err();
        let _ = std::fs::remove_dir_all(&dir);
        assert!(format!("{err:#}").contains("--san"), "{err:#}");
    }
}
