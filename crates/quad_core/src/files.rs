//! Reading the files a parameter names (`mission_file`, `calibration_file`,
//! `thrust.loss_table`, the shipped calibration resource).
//!
//! A file parameter is user input like any other: it may name a directory, a device that
//! never ends (`/dev/zero`, `/dev/urandom`), a FIFO that blocks until someone writes, or a
//! file far larger than any mission. [`read_parameter_file`] accepts only a regular file of
//! at most [`MAX_PARAMETER_FILE_BYTES`] and refuses everything else at once, with an error
//! that names the parameter, the path and the reason:
//!
//! - the type is checked on the path's metadata before opening, so a FIFO is never opened
//!   for reading (which would block until a writer comes);
//! - the file is opened non-blocking (Unix) and its type and size are checked again on
//!   the open handle, so a path swapped between the check and the open cannot get past;
//! - at most limit + 1 bytes are ever read, so a file that grows while it is read is
//!   refused instead of being read without end.

use std::fmt;
use std::fs::{File, Metadata, OpenOptions};
use std::io::Read;
use std::path::Path;

/// The largest file a parameter may name: 16 MiB. The shipped calibration is about 1 kB
/// and a waypoint mission of 100 000 points about 5 MB.
pub const MAX_PARAMETER_FILE_BYTES: u64 = 16 * 1024 * 1024;

/// Why a file parameter could not be read.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FileError {
    /// The parameter (FMI variable name) that names the file.
    pub parameter: String,
    /// The path as resolved.
    pub path: String,
    /// What is wrong.
    pub reason: String,
}

impl fmt::Display for FileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: '{}' {}", self.parameter, self.path, self.reason)
    }
}

impl std::error::Error for FileError {}

/// What kind of file `m` describes, for messages.
fn kind(m: &Metadata) -> &'static str {
    let t = m.file_type();
    if t.is_dir() {
        return "a directory";
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "a FIFO (named pipe)";
        }
        if t.is_char_device() {
            return "a character device";
        }
        if t.is_block_device() {
            return "a block device";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    "not a regular file"
}

/// Refuses `m` unless it is a regular file within the size limit.
fn check(m: &Metadata) -> Result<(), String> {
    if !m.is_file() {
        return Err(format!("is {}; only a regular file can be read", kind(m)));
    }
    if m.len() > MAX_PARAMETER_FILE_BYTES {
        return Err(format!(
            "is {} bytes, more than the limit of {MAX_PARAMETER_FILE_BYTES} bytes (16 MiB)",
            m.len()
        ));
    }
    Ok(())
}

fn open(path: &Path) -> std::io::Result<File> {
    let mut o = OpenOptions::new();
    o.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        o.custom_flags(libc::O_NONBLOCK);
    }
    o.open(path)
}

/// The text of the regular file at `path`, which parameter `parameter` names; refused
/// without blocking and without reading more than the limit (see the module docs).
pub fn read_parameter_file(parameter: &str, path: &Path) -> Result<String, FileError> {
    let fail = |reason: String| FileError {
        parameter: parameter.to_string(),
        path: path.display().to_string(),
        reason,
    };
    let meta = std::fs::metadata(path).map_err(|e| fail(format!("cannot be read: {e}")))?;
    check(&meta).map_err(fail)?;
    let file = open(path).map_err(|e| fail(format!("cannot be read: {e}")))?;
    let meta = file
        .metadata()
        .map_err(|e| fail(format!("cannot be read: {e}")))?;
    check(&meta).map_err(fail)?;
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    file.take(MAX_PARAMETER_FILE_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| fail(format!("cannot be read: {e}")))?;
    if bytes.len() as u64 > MAX_PARAMETER_FILE_BYTES {
        return Err(fail(format!(
            "grew past the limit of {MAX_PARAMETER_FILE_BYTES} bytes (16 MiB) while it was read"
        )));
    }
    String::from_utf8(bytes).map_err(|e| fail(format!("is not UTF-8 text: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    fn dir(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("quadfmu_files_{tag}_{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn a_regular_file_is_read() {
        let d = dir("ok");
        let f = d.join("a.json");
        std::fs::write(&f, "{\"x\": 1}").unwrap();
        assert_eq!(
            read_parameter_file("mission_file", &f).unwrap(),
            "{\"x\": 1}"
        );
        std::fs::remove_dir_all(&d).ok();
    }

    #[test]
    fn directories_devices_and_missing_files_are_refused_naming_parameter_path_reason() {
        let d = dir("bad");
        let cases: Vec<(PathBuf, &str)> = vec![
            (d.clone(), "a directory"),
            (PathBuf::from("/dev/zero"), "a character device"),
            (PathBuf::from("/dev/urandom"), "a character device"),
            (d.join("missing.json"), "cannot be read"),
        ];
        for (p, why) in cases {
            let e = read_parameter_file("calibration_file", &p).unwrap_err();
            let msg = e.to_string();
            assert!(msg.starts_with("calibration_file: '"), "{msg}");
            assert!(msg.contains(&p.display().to_string()), "{msg}");
            assert!(msg.contains(why), "{msg} should say {why}");
        }
        std::fs::remove_dir_all(&d).ok();
    }

    #[test]
    fn a_fifo_is_refused_without_blocking() {
        let d = dir("fifo");
        let f = d.join("pipe");
        let made = std::process::Command::new("mkfifo")
            .arg(&f)
            .status()
            .unwrap();
        assert!(made.success());
        let e = read_parameter_file("mission_file", &f).unwrap_err();
        assert!(e.reason.contains("FIFO"), "{e}");
        std::fs::remove_dir_all(&d).ok();
    }

    #[test]
    fn a_file_over_the_limit_is_refused_before_it_is_read() {
        let d = dir("big");
        let f = d.join("sparse.csv");
        let file = File::create(&f).unwrap();
        file.set_len(MAX_PARAMETER_FILE_BYTES + 1).unwrap();
        let e = read_parameter_file("thrust.loss_table", &f).unwrap_err();
        assert!(e.reason.contains("16777217 bytes"), "{e}");
        assert!(e.reason.contains("limit"), "{e}");
        // Exactly the limit is accepted (zero bytes are valid UTF-8).
        file.set_len(MAX_PARAMETER_FILE_BYTES).unwrap();
        assert_eq!(
            read_parameter_file("thrust.loss_table", &f).unwrap().len() as u64,
            MAX_PARAMETER_FILE_BYTES
        );
        std::fs::remove_dir_all(&d).ok();
    }
}
