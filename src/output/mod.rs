//! Outputs other tools read. Every file is written whole or not at all
//! ([`write_atomic`]): to a temporary name beside the target, then renamed over it.

pub mod csv;
pub mod export;
pub mod geojson;
pub mod json;
pub mod kml;
pub mod mission;
pub mod plot;
pub mod qgc_plan;
pub mod wpl;

use std::io::Write;
use std::path::{Path, PathBuf};

/// Writes `bytes` to `path` through a temporary file in the same folder and a rename, so a
/// reader never sees a half-written file and a failure leaves any old file untouched.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), crate::Error> {
    write_all_atomic(&[(path.to_path_buf(), bytes.to_vec())])
}

/// Writes a set of files together: every file goes to a temporary name beside its target
/// first, and only when all of them are written whole are they renamed over their targets.
/// A failure while writing removes every temporary and leaves all targets untouched, so a
/// run that fails half-way leaves neither partial files nor a mix of old and new outputs.
pub fn write_all_atomic(files: &[(PathBuf, Vec<u8>)]) -> Result<(), crate::Error> {
    let fail = |path: &Path, message: String| crate::Error::Output {
        path: path.display().to_string(),
        message,
    };
    let mut written: Vec<(PathBuf, &Path)> = Vec::with_capacity(files.len());
    let remove_all = |written: &[(PathBuf, &Path)]| {
        for (tmp, _) in written {
            let _ = std::fs::remove_file(tmp);
        }
    };
    for (path, bytes) in files {
        let dir = match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        let Some(name) = path.file_name() else {
            remove_all(&written);
            return Err(fail(path, "not a file name".into()));
        };
        let tmp = dir.join(format!(
            ".{}.{}.tmp",
            name.to_string_lossy(),
            std::process::id()
        ));
        let result = (|| {
            let mut f = std::fs::File::create(&tmp)?;
            f.write_all(bytes)?;
            f.sync_all()
        })();
        if let Err(e) = result {
            let _ = std::fs::remove_file(&tmp);
            remove_all(&written);
            return Err(fail(path, e.to_string()));
        }
        written.push((tmp, path));
    }
    for (i, (tmp, path)) in written.iter().enumerate() {
        if let Err(e) = std::fs::rename(tmp, path) {
            // Renames within one folder fail only for reasons that a second try won't fix
            // (a target that became a directory, say): keep what was renamed, drop the rest.
            remove_all(&written[i..]);
            return Err(fail(path, e.to_string()));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atomic_write_replaces_whole_and_leaves_no_temporary() {
        let dir = std::env::temp_dir().join(format!("uavmilp-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("out.json");
        write_atomic(&path, b"first").unwrap();
        write_atomic(&path, b"second").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"second");
        let leftovers: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .filter(|e| {
                e.as_ref()
                    .unwrap()
                    .file_name()
                    .to_string_lossy()
                    .ends_with(".tmp")
            })
            .collect();
        assert!(leftovers.is_empty());
        // A path in a folder that does not exist fails and creates nothing.
        assert!(write_atomic(&dir.join("missing/out.json"), b"x").is_err());
        // A set with one unwritable member writes none of them and clobbers nothing.
        let set = vec![
            (path.clone(), b"third".to_vec()),
            (dir.join("new.csv"), b"x".to_vec()),
            (dir.join("missing/out.svg"), b"y".to_vec()),
        ];
        assert!(write_all_atomic(&set).is_err());
        assert_eq!(std::fs::read(&path).unwrap(), b"second");
        assert!(!dir.join("new.csv").exists());
        let names: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names, vec!["out.json".to_string()]);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
