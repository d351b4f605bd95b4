//! Outputs other tools read. Every file is written whole or not at all
//! ([`write_atomic`]): to a temporary name beside the target, then renamed over it.

pub mod csv;
pub mod export;
pub mod geojson;
pub mod json;
pub mod kml;
pub mod mission;
pub mod plot;
pub mod plot_terrain;
mod plot_text;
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
///
/// A path that is a symbolic link is written through: the temporary goes beside the link's
/// final target and is renamed over that target, so the link stays a link ([`final_target`]).
/// A path that names something other than a regular file or nothing (a pipe, a terminal,
/// `/dev/stdout`, `/dev/null`) is a stream: it is opened and written in place, after every
/// regular file has been renamed, since renaming over it would replace the device node.
pub fn write_all_atomic(files: &[(PathBuf, Vec<u8>)]) -> Result<(), crate::Error> {
    let fail = |path: &Path, message: String| crate::Error::Output {
        path: path.display().to_string(),
        message,
    };
    let mut written: Vec<(PathBuf, PathBuf, &Path)> = Vec::with_capacity(files.len());
    let mut streams: Vec<(&Path, &[u8])> = Vec::new();
    let remove_all = |written: &[(PathBuf, PathBuf, &Path)]| {
        for (tmp, _, _) in written {
            let _ = std::fs::remove_file(tmp);
        }
    };
    for (path, bytes) in files {
        match std::fs::metadata(path) {
            Ok(m) if m.is_dir() => {
                remove_all(&written);
                return Err(fail(path, "is a directory".into()));
            }
            Ok(m) if !m.is_file() => {
                streams.push((path, bytes));
                continue;
            }
            _ => {}
        }
        let target = match final_target(path) {
            Ok(t) => t,
            Err(e) => {
                remove_all(&written);
                return Err(fail(path, e.to_string()));
            }
        };
        let dir = match target.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        let Some(name) = target.file_name() else {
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
        written.push((tmp, target, path));
    }
    for (i, (tmp, target, path)) in written.iter().enumerate() {
        if let Err(e) = std::fs::rename(tmp, target) {
            // Renames within one folder fail only for reasons that a second try won't fix
            // (a target that became a directory, say): keep what was renamed, drop the rest.
            remove_all(&written[i..]);
            return Err(fail(path, e.to_string()));
        }
    }
    for (path, bytes) in streams {
        std::fs::OpenOptions::new()
            .write(true)
            .open(path)
            .and_then(|mut f| f.write_all(bytes))
            .map_err(|e| fail(path, e.to_string()))?;
    }
    Ok(())
}

/// The file a write to `path` lands in: `path` itself, or, when it is a symbolic link, the
/// end of its chain of links (each relative link read from its own folder), whether or not
/// that end exists yet. Folders on the way are left as they are.
pub fn final_target(path: &Path) -> std::io::Result<PathBuf> {
    // Linux's own limit on links followed in one lookup.
    const MAX_LINKS: usize = 40;
    let mut current = path.to_path_buf();
    for _ in 0..MAX_LINKS {
        match std::fs::symlink_metadata(&current) {
            Ok(m) if m.file_type().is_symlink() => {
                let next = std::fs::read_link(&current)?;
                current = match current.parent() {
                    Some(dir) if next.is_relative() => dir.join(next),
                    _ => next,
                };
            }
            Ok(_) => return Ok(current),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(current),
            Err(e) => return Err(e),
        }
    }
    Err(std::io::Error::other(format!(
        "more than {MAX_LINKS} symbolic links in a chain"
    )))
}

#[cfg(test)]
mod tests {
    use super::*;
    #[cfg(unix)]
    use std::os::unix::fs::FileTypeExt;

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

    #[cfg(unix)]
    #[test]
    fn writes_go_through_symbolic_links_and_into_streams() {
        let dir = std::env::temp_dir().join(format!("uavmilp-links-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("real")).unwrap();
        let real = dir.join("real").join("report.json");
        std::fs::write(&real, "old").unwrap();
        // A relative link, read from its own folder, and a link to that link.
        let link = dir.join("link.json");
        std::os::unix::fs::symlink("real/report.json", &link).unwrap();
        let chain = dir.join("chain.json");
        std::os::unix::fs::symlink(&link, &chain).unwrap();
        // A dangling link: the write creates its target.
        let dangling = dir.join("dangling.csv");
        std::os::unix::fs::symlink("real/new.csv", &dangling).unwrap();
        write_all_atomic(&[
            (chain.clone(), b"new".to_vec()),
            (dangling.clone(), b"csv".to_vec()),
            (PathBuf::from("/dev/null"), b"discarded".to_vec()),
        ])
        .unwrap();
        assert_eq!(std::fs::read(&real).unwrap(), b"new");
        assert_eq!(std::fs::read(dir.join("real/new.csv")).unwrap(), b"csv");
        for l in [&link, &chain, &dangling] {
            assert!(
                std::fs::symlink_metadata(l)
                    .unwrap()
                    .file_type()
                    .is_symlink()
            );
        }
        assert!(
            std::fs::symlink_metadata("/dev/null")
                .unwrap()
                .file_type()
                .is_char_device()
        );
        assert_eq!(final_target(&chain).unwrap(), dir.join("real/report.json"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
