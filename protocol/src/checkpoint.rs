//! Checkpoint files: the complete state of a run at a step boundary, written by
//! `--checkpoint-every` and read back by `--restart`.
//!
//! Layout (all integers little-endian):
//!
//! | bytes | content |
//! |---|---|
//! | 8 | [`MAGIC`] `HVICKPT\0` |
//! | 4 | format version ([`FORMAT_VERSION`], u32) |
//! | 4 | length H of the header (u32) |
//! | H | [`Header`], postcard-encoded |
//! | 8 | length B of the body (u64) |
//! | B | the body (the writer's own state type), postcard-encoded |
//! | 4 | CRC-32C (Castagnoli) of every byte before it (u32) |
//!
//! The checksum covers the magic, the version, the header and the body, so any flipped
//! byte is refused as [`CheckpointError::Checksum`] before anything is decoded. CRC-32C
//! (the `crc32c` crate, SSE4.2 / ARMv8 instructions where present) because the threat
//! is accidental damage, not forgery: it finds every error burst up to 32 bits and all
//! but 2⁻³² of longer ones, at several GB/s, with no key to manage; a cryptographic
//! hash (BLAKE3) would add nothing against a disk or a copy gone wrong.
//!
//! postcard writes an f64 as its 8 IEEE-754 bytes, so every float comes back bit for
//! bit. A file is written to a temporary sibling, synced and renamed into place, so a
//! reader never sees a half-written checkpoint.
//!
//! The output files a run appends to (`history.csv`, `gauges.csv`, ...) are continued
//! with [`resume_file`]: the checkpoint keeps each file's length in bytes at the moment
//! it was written (after a flush), and a restart cuts the file back to that length.
use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use serde::Serialize;
use serde::de::DeserializeOwned;

/// First bytes of every checkpoint file.
pub const MAGIC: [u8; 8] = *b"HVICKPT\0";

/// Version of the layout and of the state types inside; a file of another version is
/// refused.
pub const FORMAT_VERSION: u32 = 6;

/// What a checkpoint is of: checked against the run that wants to continue it.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Header {
    /// Case name.
    pub case: String,
    /// Resolution preset applied, if any.
    pub resolution: Option<String>,
    /// Fingerprint of the fully resolved case (after presets and overrides), see
    /// [`fingerprint`].
    pub fingerprint: u64,
    /// Which run loop wrote it: `sph`, `fem` or `coupled`.
    pub solver: String,
    /// Steps completed.
    pub step: u64,
    /// Simulated time reached (s).
    pub time: f64,
}

/// Why a checkpoint could not be written or read; always names the file.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    /// Reading, writing, syncing or renaming the file failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file concerned.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// The file does not start with [`MAGIC`].
    #[error("{}: not a checkpoint file (wrong magic bytes)", path.display())]
    Magic {
        /// The file concerned.
        path: PathBuf,
    },
    /// The file is of another [`FORMAT_VERSION`].
    #[error(
        "{}: checkpoint format version {found}, this build reads version {FORMAT_VERSION}",
        path.display()
    )]
    Version {
        /// The file concerned.
        path: PathBuf,
        /// Format version the file declares.
        found: u32,
    },
    /// The file ends before the lengths in it say it should.
    #[error("{}: truncated checkpoint ({found} bytes, {expected} expected)", path.display())]
    Truncated {
        /// The file concerned.
        path: PathBuf,
        /// Length of the file (bytes).
        found: u64,
        /// Length needed to read the next part (bytes).
        expected: u64,
    },
    /// The stored CRC-32C does not match the bytes: the file was damaged.
    #[error(
        "{}: damaged checkpoint (CRC-32C {found:08x} stored, {computed:08x} computed)",
        path.display()
    )]
    Checksum {
        /// The file concerned.
        path: PathBuf,
        /// Checksum stored in the file.
        found: u32,
        /// Checksum of the file's bytes.
        computed: u32,
    },
    /// The header or the body cannot be encoded or decoded.
    #[error("{}: corrupt checkpoint: {message}", path.display())]
    Corrupt {
        /// The file concerned.
        path: PathBuf,
        /// What failed: postcard's error, prefixed by the part.
        message: String,
    },
    /// The file is sound but does not fit this run: another solver, case, resolution
    /// or case fingerprint ([`check`]), nothing left to run ([`check_end`]), or an output
    /// file shorter than the checkpoint recorded ([`resume_file`]).
    #[error("{}: {message}", path.display())]
    Mismatch {
        /// The file concerned.
        path: PathBuf,
        /// What does not fit.
        message: String,
    },
}

impl CheckpointError {
    /// The file concerned.
    pub fn path(&self) -> &Path {
        match self {
            Self::Io { path, .. }
            | Self::Magic { path }
            | Self::Version { path, .. }
            | Self::Truncated { path, .. }
            | Self::Checksum { path, .. }
            | Self::Corrupt { path, .. }
            | Self::Mismatch { path, .. } => path,
        }
    }

    fn io(path: &Path, source: std::io::Error) -> Self {
        Self::Io {
            path: path.to_owned(),
            source,
        }
    }
}

/// 64-bit FNV-1a hash of `text`: the fingerprint of a resolved case, from its `Debug`
/// text (which writes every f64 in its shortest round-trip form, so any change of a
/// value changes it).
pub fn fingerprint(text: &str) -> u64 {
    text.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// Writes `header` and `body` to `path` atomically (temporary sibling, sync, rename).
pub fn write<T: Serialize>(path: &Path, header: &Header, body: &T) -> Result<(), CheckpointError> {
    let corrupt = |e: postcard::Error| CheckpointError::Corrupt {
        path: path.to_owned(),
        message: format!("cannot encode: {e}"),
    };
    let head = postcard::to_stdvec(header).map_err(corrupt)?;
    let body = postcard::to_stdvec(body).map_err(corrupt)?;
    let mut bytes = Vec::with_capacity(28 + head.len() + body.len());
    bytes.extend_from_slice(&MAGIC);
    bytes.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    bytes.extend_from_slice(&(head.len() as u32).to_le_bytes());
    bytes.extend_from_slice(&head);
    bytes.extend_from_slice(&(body.len() as u64).to_le_bytes());
    bytes.extend_from_slice(&body);
    let crc = crc32c::crc32c(&bytes);
    bytes.extend_from_slice(&crc.to_le_bytes());
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.tmp"));
    let mut file = File::create(&tmp).map_err(|e| CheckpointError::io(&tmp, e))?;
    file.write_all(&bytes)
        .and_then(|_| file.sync_all())
        .map_err(|e| CheckpointError::io(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| CheckpointError::io(path, e))
}

/// Reads the checkpoint `path`: its header and body. Wrong magic, another format
/// version, a truncated or undecodable file are errors naming the file.
pub fn read<T: DeserializeOwned>(path: &Path) -> Result<(Header, T), CheckpointError> {
    let bytes = std::fs::read(path).map_err(|e| CheckpointError::io(path, e))?;
    let (header, body) = split(path, &bytes)?;
    let body: T = postcard::from_bytes(body).map_err(|e| CheckpointError::Corrupt {
        path: path.to_owned(),
        message: format!("state: {e}"),
    })?;
    Ok((header, body))
}

/// Reads the checkpoint `path` as [`read`] does, but checks its header against
/// `expected` ([`check`]; its step and time are not compared) before decoding the body,
/// so that a file of another solver or case is refused as such, not as an undecodable
/// state.
pub fn read_checked<T: DeserializeOwned>(
    path: &Path,
    expected: &Header,
) -> Result<(Header, T), CheckpointError> {
    let bytes = std::fs::read(path).map_err(|e| CheckpointError::io(path, e))?;
    let (header, body) = split(path, &bytes)?;
    check(path, &header, expected)?;
    let body: T = postcard::from_bytes(body).map_err(|e| CheckpointError::Corrupt {
        path: path.to_owned(),
        message: format!("state: {e}"),
    })?;
    Ok((header, body))
}

/// Checks, before a restart changes anything, that the checkpoint `path` is sound
/// (magic, version, lengths, checksum, header) and belongs to the run `expected`
/// ([`check`]) that ends at `end` ([`check_end`]); gives its header.
pub fn check_restart(path: &Path, expected: &Header, end: f64) -> Result<Header, CheckpointError> {
    let found = read_header(path)?;
    check(path, &found, expected)?;
    check_end(path, &found, end)?;
    Ok(found)
}

/// Reads only the header of the checkpoint `path` (checking the file as [`read`] does,
/// except for decoding the body).
pub fn read_header(path: &Path) -> Result<Header, CheckpointError> {
    let bytes = std::fs::read(path).map_err(|e| CheckpointError::io(path, e))?;
    split(path, &bytes).map(|(h, _)| h)
}

/// The decoded header and the body bytes of the checkpoint file `file` read from
/// `path`.
fn split<'a>(path: &Path, file: &'a [u8]) -> Result<(Header, &'a [u8]), CheckpointError> {
    let truncated = |expected: usize| CheckpointError::Truncated {
        path: path.to_owned(),
        found: file.len() as u64,
        expected: expected as u64,
    };
    if file.len() < MAGIC.len() || file[..MAGIC.len()] != MAGIC {
        return Err(CheckpointError::Magic {
            path: path.to_owned(),
        });
    }
    let word = |at: usize| -> Result<u32, CheckpointError> {
        let b = file.get(at..at + 4).ok_or_else(|| truncated(at + 4))?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    };
    let version = word(8)?;
    if version != FORMAT_VERSION {
        return Err(CheckpointError::Version {
            path: path.to_owned(),
            found: version,
        });
    }
    let head_end = 16 + word(12)? as usize;
    let head = file.get(16..head_end).ok_or_else(|| truncated(head_end))?;
    let len = file
        .get(head_end..head_end + 8)
        .ok_or_else(|| truncated(head_end + 8))?;
    let body_len = u64::from_le_bytes(len.try_into().unwrap_or([0; 8]));
    let body_start = head_end + 8;
    let end = usize::try_from(body_len)
        .ok()
        .and_then(|n| body_start.checked_add(n))
        .ok_or_else(|| truncated(usize::MAX))?;
    if file.len() != end.saturating_add(4) {
        return Err(truncated(end.saturating_add(4)));
    }
    let crc = &file[end..];
    let found = u32::from_le_bytes([crc[0], crc[1], crc[2], crc[3]]);
    let computed = crc32c::crc32c(&file[..end]);
    if found != computed {
        return Err(CheckpointError::Checksum {
            path: path.to_owned(),
            found,
            computed,
        });
    }
    let header: Header = postcard::from_bytes(head).map_err(|e| CheckpointError::Corrupt {
        path: path.to_owned(),
        message: format!("header: {e}"),
    })?;
    Ok((header, &file[body_start..end]))
}

/// Checks that the checkpoint `path` with header `found` belongs to the run described
/// by `expected` (same solver, case name, resolution and case fingerprint).
pub fn check(path: &Path, found: &Header, expected: &Header) -> Result<(), CheckpointError> {
    let mismatch = |message: String| CheckpointError::Mismatch {
        path: path.to_owned(),
        message,
    };
    if found.solver != expected.solver {
        return Err(mismatch(format!(
            "checkpoint of a `{}` run, this is a `{}` run",
            found.solver, expected.solver
        )));
    }
    if found.case != expected.case || found.resolution != expected.resolution {
        return Err(mismatch(format!(
            "checkpoint of case `{}` ({}), this run is of `{}` ({})",
            found.case,
            found.resolution.as_deref().unwrap_or("as written"),
            expected.case,
            expected.resolution.as_deref().unwrap_or("as written"),
        )));
    }
    if found.fingerprint != expected.fingerprint {
        return Err(mismatch(format!(
            "checkpoint of case `{}` with other settings (the case file, a preset or a --set \
             value differs from the run that wrote it)",
            found.case
        )));
    }
    Ok(())
}

/// Checks that a run ending at `end` (s) has steps left after the checkpoint `found`.
/// The end time is one of the two settings a restart may change (the other is the
/// measurement time), to run a case further than the run that wrote the checkpoint; the
/// program that drives the run (a standalone solver, the coupler) checks it.
pub fn check_end(path: &Path, found: &Header, end: f64) -> Result<(), CheckpointError> {
    if found.time < end * (1.0 - 1e-12) {
        return Ok(());
    }
    Err(CheckpointError::Mismatch {
        path: path.to_owned(),
        message: format!(
            "checkpoint at t = {:e} s, this run ends at time.end = {end:e} s: nothing left to \
             run (a restart may set a later end)",
            found.time
        ),
    })
}

/// Opens the output file `to` to continue it from a checkpoint that recorded it at
/// `len` bytes in the file `from` (the same file when a run restarts in the folder that
/// holds its checkpoint): cuts it back to `len`, or copies the first `len` bytes of
/// `from` into a fresh `to`, and positions at the end. A `from` shorter than `len` (or
/// missing) is an error.
pub fn resume_file(from: &Path, to: &Path, len: u64) -> Result<File, CheckpointError> {
    let found = std::fs::metadata(from)
        .map_err(|e| CheckpointError::io(from, e))?
        .len();
    if found < len {
        return Err(CheckpointError::Mismatch {
            path: from.to_owned(),
            message: format!(
                "holds {found} bytes, the checkpoint recorded {len}: not the output folder the \
                 checkpoint was written in, or changed since"
            ),
        });
    }
    if !same_file(from, to) {
        let mut source = File::open(from).map_err(|e| CheckpointError::io(from, e))?;
        let mut target = File::create(to).map_err(|e| CheckpointError::io(to, e))?;
        std::io::copy(&mut (&mut source).take(len), &mut target)
            .map_err(|e| CheckpointError::io(to, e))?;
    }
    let mut file = OpenOptions::new()
        .write(true)
        .open(to)
        .map_err(|e| CheckpointError::io(to, e))?;
    file.set_len(len)
        .and_then(|_| file.seek(SeekFrom::Start(len)))
        .map_err(|e| CheckpointError::io(to, e))?;
    Ok(file)
}

/// Copies the finished output file `from` (a frame written before the checkpoint) to
/// `to`, unless they are the same file.
pub fn carry_file(from: &Path, to: &Path) -> Result<(), CheckpointError> {
    if same_file(from, to) {
        return Ok(());
    }
    std::fs::copy(from, to)
        .map(|_| ())
        .map_err(|e| CheckpointError::io(from, e))
}

fn same_file(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    }
}

/// The length in bytes of what has been written through `file` (call after a flush).
pub fn written_len(path: &Path, file: &mut File) -> Result<u64, CheckpointError> {
    file.stream_position()
        .map_err(|e| CheckpointError::io(path, e))
}

/// When checkpoints are due: at the first step boundary at or after each multiple of
/// `every` (s), counted from t = 0.
#[derive(Clone, Copy, Debug)]
pub struct Cadence {
    every: f64,
    done: u64,
}

impl Cadence {
    /// The cadence of a run that starts (or restarts) at `start` (s); `None` without
    /// checkpoints.
    pub fn new(every: Option<f64>, start: f64) -> Option<Self> {
        let every = every?;
        Some(Self {
            every,
            done: Self::index(every, start),
        })
    }

    fn index(every: f64, t: f64) -> u64 {
        (t / every * (1.0 + 1e-12)).floor() as u64
    }

    /// Whether a checkpoint is due at the step boundary `t` (s); counts it as written.
    pub fn due(&mut self, t: f64) -> bool {
        let k = Self::index(self.every, t);
        let due = k > self.done;
        self.done = self.done.max(k);
        due
    }
}

/// `--checkpoint-every` and `--restart` of a run.
#[derive(Clone, Debug, Default)]
pub struct CheckpointOptions {
    /// Write `checkpoint.bin` into the output folder at the first step boundary at or
    /// after each multiple of this simulated time (s); `None`: never.
    pub every: Option<f64>,
    /// Continue from this checkpoint file instead of starting at t = 0.
    pub restart: Option<PathBuf>,
}

/// Name of the checkpoint file in an output folder (the latest replaces the one before).
pub const FILE_NAME: &str = "checkpoint.bin";

#[cfg(test)]
mod tests {
    use super::*;

    fn header() -> Header {
        Header {
            case: "c".into(),
            resolution: Some("coarse".into()),
            fingerprint: fingerprint("case text"),
            solver: "sph".into(),
            step: 7,
            time: 1.0e-7,
        }
    }

    /// A fresh scratch folder, removed again when the test is done with it.
    struct Scratch(PathBuf);

    impl std::ops::Deref for Scratch {
        type Target = PathBuf;
        fn deref(&self) -> &PathBuf {
            &self.0
        }
    }

    impl Drop for Scratch {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }

    fn dir(name: &str) -> Scratch {
        let d = std::env::temp_dir().join(format!("hvi-ckpt-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        Scratch(d)
    }

    #[test]
    fn round_trip_is_bit_exact() {
        let d = dir("round");
        let path = d.join("c.bin");
        let body = (vec![0.1_f64, -0.0, f64::MIN_POSITIVE / 3.0, f64::NAN], 5u64);
        write(&path, &header(), &body).unwrap();
        let (h, b): (Header, (Vec<f64>, u64)) = read(&path).unwrap();
        assert_eq!(h, header());
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&b.0), bits(&body.0));
        assert_eq!(b.1, 5);
    }

    #[test]
    fn bad_files_are_named_errors() {
        let d = dir("bad");
        let path = d.join("c.bin");
        write(&path, &header(), &vec![1.0_f64; 10]).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        let cut = d.join("cut.bin");
        std::fs::write(&cut, &bytes[..bytes.len() - 3]).unwrap();
        let e = read::<Vec<f64>>(&cut).unwrap_err();
        assert!(matches!(e, CheckpointError::Truncated { .. }), "{e}");
        assert!(e.to_string().contains("cut.bin"), "{e}");
        let junk = d.join("junk.bin");
        std::fs::write(&junk, b"history.csv").unwrap();
        assert!(matches!(
            read::<Vec<f64>>(&junk),
            Err(CheckpointError::Magic { .. })
        ));
        let mut other = bytes.clone();
        other[8] = 99;
        let old = d.join("old.bin");
        std::fs::write(&old, &other).unwrap();
        assert!(matches!(
            read::<Vec<f64>>(&old),
            Err(CheckpointError::Version { found: 99, .. })
        ));
        let mut expected = header();
        expected.fingerprint ^= 1;
        let e = check(&path, &header(), &expected).unwrap_err();
        assert!(e.to_string().contains("other settings"), "{e}");
        let at = header().time;
        assert!(check_end(&path, &header(), 2.0 * at).is_ok());
        let e = check_end(&path, &header(), at).unwrap_err();
        assert!(e.to_string().contains("nothing left to run"), "{e}");
    }

    #[test]
    fn every_flipped_byte_is_refused_naming_the_file() {
        let d = dir("flip");
        let path = d.join("c.bin");
        write(&path, &header(), &vec![0.25_f64; 64]).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        let flipped = d.join("flipped.bin");
        for at in 0..bytes.len() {
            for mask in [0x01_u8, 0x80, 0xff] {
                let mut damaged = bytes.clone();
                damaged[at] ^= mask;
                std::fs::write(&flipped, &damaged).unwrap();
                let e = read::<Vec<f64>>(&flipped).expect_err("a flipped byte is refused");
                let text = e.to_string();
                assert!(text.contains("flipped.bin"), "byte {at}: {text}");
                assert!(!text.contains('\n'), "one line: {text}");
                assert!(
                    check_restart(&flipped, &header(), 1.0).is_err(),
                    "byte {at} passed the restart check"
                );
            }
        }
        assert!(check_restart(&path, &header(), 1.0).is_ok());
    }

    #[test]
    fn resume_cuts_back_or_copies() {
        let d = dir("resume");
        let path = d.join("h.csv");
        std::fs::write(&path, "a\nb\nc\n").unwrap();
        let copy = d.join("copy.csv");
        let mut f = resume_file(&path, &copy, 4).unwrap();
        f.write_all(b"y\n").unwrap();
        drop(f);
        assert_eq!(std::fs::read_to_string(&copy).unwrap(), "a\nb\ny\n");
        let mut f = resume_file(&path, &path, 4).unwrap();
        f.write_all(b"x\n").unwrap();
        drop(f);
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "a\nb\nx\n");
        assert!(resume_file(&path, &copy, 100).is_err());
    }

    #[test]
    fn cadence_counts_multiples() {
        let mut c = Cadence::new(Some(1.0), 0.0).unwrap();
        let due: Vec<bool> = [0.4, 0.9, 1.0, 1.5, 2.7, 2.8].map(|t| c.due(t)).into();
        assert_eq!(due, [false, false, true, false, true, false]);
        let mut c = Cadence::new(Some(1.0), 1.2).unwrap();
        assert!(!c.due(1.9));
        assert!(c.due(2.0));
        assert!(Cadence::new(None, 0.0).is_none());
    }
}
