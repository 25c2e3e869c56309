//! The namespace specifications embedded under `/specifications` in every NWB file, as
//! pynwb's `cache_spec` stores them, so that a reader without ndx-pose installed (or with
//! other versions of the schemas) opens the file with the types it was written with.
//!
//! The texts are the JSON that pynwb 4.2.0 (hdmf 6.2.0, ndx-pose 0.4.0) writes, copied byte
//! for byte by `tools/gen_export_fixtures.py` into `crates/export/specs/` (BSD-3-Clause; see
//! `specs/README.md`).

/// One specification source: `/specifications/<namespace>/<version>/<name>`.
pub(crate) struct Spec {
    /// Namespace name (`core`, `hdmf-common`, `hdmf-experimental`, `ndx-pose`).
    pub namespace: &'static str,
    /// Namespace version.
    pub version: &'static str,
    /// Dataset name (`namespace`, `nwb.base`, ...).
    pub name: &'static str,
    /// The JSON text.
    pub text: &'static str,
}

macro_rules! spec {
    ($namespace:literal, $version:literal, $name:literal) => {
        Spec {
            namespace: $namespace,
            version: $version,
            name: $name,
            text: include_str!(concat!(
                "../specs/",
                $namespace,
                "/",
                $version,
                "/",
                $name,
                ".json"
            )),
        }
    };
}

/// Every embedded source, namespace by namespace.
pub(crate) const SPECS: &[Spec] = &[
    spec!("core", "2.11.0", "namespace"),
    spec!("core", "2.11.0", "nwb.base"),
    spec!("core", "2.11.0", "nwb.behavior"),
    spec!("core", "2.11.0", "nwb.device"),
    spec!("core", "2.11.0", "nwb.ecephys"),
    spec!("core", "2.11.0", "nwb.epoch"),
    spec!("core", "2.11.0", "nwb.event"),
    spec!("core", "2.11.0", "nwb.file"),
    spec!("core", "2.11.0", "nwb.icephys"),
    spec!("core", "2.11.0", "nwb.image"),
    spec!("core", "2.11.0", "nwb.misc"),
    spec!("core", "2.11.0", "nwb.ogen"),
    spec!("core", "2.11.0", "nwb.ophys"),
    spec!("core", "2.11.0", "nwb.retinotopy"),
    spec!("hdmf-common", "1.10.0", "base"),
    spec!("hdmf-common", "1.10.0", "namespace"),
    spec!("hdmf-common", "1.10.0", "resources"),
    spec!("hdmf-common", "1.10.0", "sparse"),
    spec!("hdmf-common", "1.10.0", "table"),
    spec!("hdmf-experimental", "0.6.0", "experimental"),
    spec!("hdmf-experimental", "0.6.0", "namespace"),
    spec!("ndx-pose", "0.4.0", "namespace"),
    spec!("ndx-pose", "0.4.0", "ndx-pose.extensions"),
];

/// Version of the NWB core schema embedded (the file's `nwb_version`).
pub const NWB_VERSION: &str = "2.11.0";
/// Version of the ndx-pose schema embedded.
pub const NDX_POSE_VERSION: &str = "0.4.0";

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    #[test]
    fn every_committed_spec_file_is_embedded_and_is_json_text() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("specs");
        let mut on_disk = Vec::new();
        for namespace in std::fs::read_dir(&root).unwrap() {
            let namespace = namespace.unwrap().path();
            if !namespace.is_dir() {
                continue;
            }
            for version in std::fs::read_dir(&namespace).unwrap() {
                for file in std::fs::read_dir(version.unwrap().path()).unwrap() {
                    let file = file.unwrap().path();
                    on_disk.push(file.strip_prefix(&root).unwrap().to_path_buf());
                }
            }
        }
        on_disk.sort();
        let mut embedded: Vec<_> = SPECS
            .iter()
            .map(|s| {
                Path::new(s.namespace)
                    .join(s.version)
                    .join(format!("{}.json", s.name))
            })
            .collect();
        embedded.sort();
        assert_eq!(on_disk, embedded);
        for spec in SPECS {
            assert!(
                spec.text.starts_with('{') && spec.text.ends_with('}'),
                "{}",
                spec.name
            );
        }
        let versions = |namespace: &str| -> Vec<&str> {
            let mut v: Vec<&str> = SPECS
                .iter()
                .filter(|s| s.namespace == namespace)
                .map(|s| s.version)
                .collect();
            v.dedup();
            v
        };
        assert_eq!(versions("core"), [NWB_VERSION]);
        assert_eq!(versions("ndx-pose"), [NDX_POSE_VERSION]);
    }
}
