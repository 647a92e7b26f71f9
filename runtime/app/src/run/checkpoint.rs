//! Checkpoints: the whole state of a run at one step, enough to continue it
//! bitwise as if it had never stopped.
//!
//! A checkpoint holds the scene's text and the command-line settings it ran with,
//! the step, the columns the window has moved, the tip record so far, and every
//! allocated array with its halo. Values are stored as little-endian `f64`
//! (an `f32` converts to `f64` and back exactly).
//!
//! File layout (`checkpoint_<step>.ckpt`):
//!
//! ```text
//! MAGIC (16 bytes) | header length: u64 LE | header: JSON | arrays: f64 LE, in header order | CRC-32 of all before: u32 LE
//! ```
//!
//! Writing is atomic: the bytes go to a hidden temporary file in the same folder,
//! which is flushed to disk and then renamed, so a checkpoint file either is
//! complete or does not exist under its final name. Reading checks the magic, the
//! lengths and the checksum; [`latest`] falls back to the previous checkpoint when
//! the newest one is damaged.

use crate::analysis::tip::Tip;
use serde::{Deserialize, Serialize};
use stagger_runtime::model::Model;
use stagger_runtime::real::Real;
use std::io::Write;
use std::path::{Path, PathBuf};

const MAGIC: &[u8; 16] = b"stagger-ckpt-v1\n";

/// How a run was started: what a resumed run needs to rebuild it.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Provenance {
    /// The scene file's name as given (for messages).
    pub scene_name: String,
    /// The scene file's text when the run started.
    pub scene_text: String,
    /// `--set` overrides, in order.
    pub sets: Vec<(String, f64)>,
    /// `--t-end`, if given.
    pub t_end: Option<f64>,
    /// `--force`, if given.
    pub force: bool,
}

/// One array as stored.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ArrayHeader {
    /// Name of the slot it holds (`phi`, `u.x`).
    pub slot: String,
    /// Array rows, halo included.
    pub rows: usize,
    /// Array columns, halo included.
    pub cols: usize,
}

/// Everything but the arrays.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Header {
    /// Name of the model the run used.
    pub model: String,
    /// `"f32"` or `"f64"`, the float type the run stepped in.
    pub precision: String,
    /// How the run was started.
    pub provenance: Provenance,
    /// Steps done.
    pub step: u64,
    /// Simulated time after those steps.
    pub time: f64,
    /// Columns the moving window has moved.
    pub shifts: u64,
    /// Seconds spent stepping so far (carried into the summary).
    pub step_seconds: f64,
    /// The tip record so far.
    pub track: Vec<(f64, Tip)>,
    /// The largest intact energy density seen so far.
    pub max_energy: Option<f64>,
    /// The arrays that follow the header, in order.
    pub arrays: Vec<ArrayHeader>,
}

/// A checkpoint read back.
#[derive(Clone, Debug)]
pub struct Checkpoint {
    /// The file it was read from.
    pub path: PathBuf,
    /// Everything but the arrays.
    pub header: Header,
    /// The arrays, in header order, row-major with the halo.
    pub data: Vec<Vec<f64>>,
}

/// The state of every allocated slot, copied (the last good state a run keeps in
/// memory between checks).
#[derive(Clone, Debug)]
pub struct State {
    /// Slot and shape of each array.
    pub arrays: Vec<ArrayHeader>,
    /// The arrays, in the same order, row-major with the halo, as `f64`.
    pub data: Vec<Vec<f64>>,
}

impl State {
    /// Copies every allocated slot of `model`, halo included.
    pub fn capture<T: Real>(model: &dyn Model<T>) -> State {
        let mut arrays = Vec::new();
        let mut data = Vec::new();
        for (k, info) in model.info().slots.iter().enumerate() {
            if let Some(f) = model.slot(k)
                && f.is_allocated()
            {
                let a = f.array();
                arrays.push(ArrayHeader {
                    slot: info.name.to_string(),
                    rows: a.nrows(),
                    cols: a.ncols(),
                });
                data.push(a.iter().map(|v| v.as_f64()).collect());
            }
        }
        State { arrays, data }
    }

    /// Copies the arrays into `model`; every allocated slot must be present with
    /// the same shape.
    pub fn restore<T: Real>(&self, model: &mut dyn Model<T>) -> Result<(), String> {
        let slots = model.info().slots;
        for (k, info) in slots.iter().enumerate() {
            let Some(f) = model.slot_mut(k) else { continue };
            if !f.is_allocated() {
                continue;
            }
            let Some(n) = self.arrays.iter().position(|a| a.slot == info.name) else {
                return Err(format!("the checkpoint has no array for `{}`", info.name));
            };
            let a = f.array_mut();
            let h = &self.arrays[n];
            if (h.rows, h.cols) != a.dim() {
                return Err(format!(
                    "`{}` is {}x{} in the checkpoint but {}x{} in this run",
                    info.name,
                    h.rows,
                    h.cols,
                    a.nrows(),
                    a.ncols()
                ));
            }
            for (dst, src) in a.iter_mut().zip(&self.data[n]) {
                *dst = T::lit(*src);
            }
        }
        Ok(())
    }
}

/// The file name of the checkpoint at `step`: sorting names sorts steps.
pub fn file_name(step: u64) -> String {
    format!("checkpoint_{step:012}.ckpt")
}

/// The bytes of a checkpoint file.
pub fn encode(header: &Header, state: &State) -> Vec<u8> {
    let mut header = header.clone();
    header.arrays = state.arrays.clone();
    let json = serde_json::to_vec(&header).expect("headers serialise");
    let values: usize = state.data.iter().map(Vec::len).sum();
    let mut bytes = Vec::with_capacity(MAGIC.len() + 8 + json.len() + 8 * values + 4);
    bytes.extend_from_slice(MAGIC);
    bytes.extend_from_slice(&(json.len() as u64).to_le_bytes());
    bytes.extend_from_slice(&json);
    for a in &state.data {
        for v in a {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
    }
    let crc = crc32fast::hash(&bytes);
    bytes.extend_from_slice(&crc.to_le_bytes());
    bytes
}

/// Reads a checkpoint back from its bytes; `Err` says what is wrong with it.
pub fn decode(path: &Path, bytes: &[u8]) -> Result<Checkpoint, String> {
    if bytes.len() < MAGIC.len() + 8 + 4 || &bytes[..MAGIC.len()] != MAGIC {
        return Err("not a stagger checkpoint (bad magic or too short)".into());
    }
    let (body, tail) = bytes.split_at(bytes.len() - 4);
    let stored = u32::from_le_bytes(tail.try_into().expect("4 bytes"));
    let crc = crc32fast::hash(body);
    if stored != crc {
        return Err(format!(
            "checksum mismatch (stored {stored:08x}, computed {crc:08x}): the file is damaged or truncated"
        ));
    }
    let mut at = MAGIC.len();
    let len = u64::from_le_bytes(body[at..at + 8].try_into().expect("8 bytes")) as usize;
    at += 8;
    if len > body.len() - at {
        return Err("header length past the end of the file".into());
    }
    let header: Header = serde_json::from_slice(&body[at..at + len])
        .map_err(|e| format!("unreadable header: {e}"))?;
    at += len;
    let mut data = Vec::with_capacity(header.arrays.len());
    for a in &header.arrays {
        let n = a.rows * a.cols;
        if (body.len() - at) / 8 < n {
            return Err(format!("array `{}` runs past the end of the file", a.slot));
        }
        data.push(
            body[at..at + 8 * n]
                .chunks_exact(8)
                .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
                .collect(),
        );
        at += 8 * n;
    }
    if at != body.len() {
        return Err(format!("{} bytes after the last array", body.len() - at));
    }
    Ok(Checkpoint {
        path: path.to_path_buf(),
        header,
        data,
    })
}

/// Writes `bytes` to `dir/name` atomically: a temporary file, flushed to disk, then
/// renamed over the final name, then the folder flushed.
pub fn write_atomic(dir: &Path, name: &str, bytes: &[u8]) -> std::io::Result<PathBuf> {
    let tmp = dir.join(format!(".{name}.tmp"));
    let path = dir.join(name);
    {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
    }
    std::fs::rename(&tmp, &path)?;
    if let Ok(d) = std::fs::File::open(dir) {
        let _ = d.sync_all();
    }
    Ok(path)
}

/// Writes the checkpoint of `header.step` and removes all but the newest `keep`.
pub fn write(dir: &Path, header: &Header, state: &State, keep: usize) -> std::io::Result<PathBuf> {
    let path = write_atomic(dir, &file_name(header.step), &encode(header, state))?;
    let mut all = list(dir)?;
    while all.len() > keep.max(1) {
        std::fs::remove_file(all.remove(0))?;
    }
    Ok(path)
}

/// The checkpoint files in `dir`, oldest first.
pub fn list(dir: &Path) -> std::io::Result<Vec<PathBuf>> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.file_name().is_some_and(|n| {
                let n = n.to_string_lossy();
                n.starts_with("checkpoint_") && n.ends_with(".ckpt")
            })
        })
        .collect();
    v.sort();
    Ok(v)
}

/// The checkpoint in the file at `path`, read and checked ([`decode`]); the
/// error does not repeat the path.
pub fn read(path: &Path) -> Result<Checkpoint, String> {
    let bytes = std::fs::read(path).map_err(|e| e.to_string())?;
    decode(path, &bytes)
}

/// The newest checkpoint in `dir` that reads back whole, and a note for each newer
/// one that did not (so the caller can say which were skipped and why).
pub fn latest(dir: &Path) -> Result<(Checkpoint, Vec<String>), String> {
    let files = list(dir).map_err(|e| format!("cannot list {}: {e}", dir.display()))?;
    let mut skipped = Vec::new();
    for path in files.iter().rev() {
        match read(path) {
            Ok(c) => return Ok((c, skipped)),
            Err(e) => skipped.push(format!("skipped {}: {e}", path.display())),
        }
    }
    let mut msg = format!("no usable checkpoint in {}", dir.display());
    if files.is_empty() {
        msg.push_str(" (no checkpoint_*.ckpt files: was the run started with checkpoints on?)");
    }
    for s in &skipped {
        msg.push_str("\n  ");
        msg.push_str(s);
    }
    Err(msg)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> (Header, State) {
        let header = Header {
            model: "m".into(),
            precision: "f64".into(),
            provenance: Provenance {
                scene_name: "s.toml".into(),
                scene_text: "model = \"m\"\n".into(),
                sets: vec![("D".into(), 0.1 + 0.2)],
                t_end: None,
                force: false,
            },
            step: 7,
            time: 0.7,
            shifts: 1,
            step_seconds: 0.5,
            track: vec![(
                0.1,
                Tip {
                    x: 1.0 / 3.0,
                    y: 2.5,
                    branches: 1,
                    energy: Some((1.0, 2.0, f64::MIN_POSITIVE)),
                },
            )],
            max_energy: Some(std::f64::consts::PI),
            arrays: Vec::new(),
        };
        let state = State {
            arrays: vec![ArrayHeader {
                slot: "phi".into(),
                rows: 2,
                cols: 3,
            }],
            data: vec![vec![0.1, -0.0, 1e-310, 3.0, f64::MAX, 0.7]],
        };
        (header, state)
    }

    #[test]
    fn a_checkpoint_reads_back_bitwise() {
        let (h, s) = sample();
        let c = decode(Path::new("x"), &encode(&h, &s)).unwrap();
        let mut expected = h.clone();
        expected.arrays = s.arrays.clone();
        assert_eq!(c.header, expected);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&c.data[0]), bits(&s.data[0]));
    }

    #[test]
    fn every_truncation_and_every_flipped_byte_is_detected() {
        let (h, s) = sample();
        let bytes = encode(&h, &s);
        for n in 0..bytes.len() {
            assert!(
                decode(Path::new("x"), &bytes[..n]).is_err(),
                "truncated at {n}"
            );
        }
        for k in 0..bytes.len() {
            let mut b = bytes.clone();
            b[k] ^= 0x10;
            assert!(decode(Path::new("x"), &b).is_err(), "flipped byte {k}");
        }
    }

    #[test]
    fn the_newest_whole_checkpoint_is_used_and_older_ones_pruned() {
        let dir = std::env::temp_dir().join(format!("stagger-ckpt-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let (mut h, s) = sample();
        for step in [10, 20, 30] {
            h.step = step;
            write(&dir, &h, &s, 2).unwrap();
        }
        let names: Vec<_> = list(&dir).unwrap();
        assert_eq!(
            names,
            vec![dir.join(file_name(20)), dir.join(file_name(30))]
        );
        // Damage the newest: the one before it is used, and the skip is reported.
        let newest = dir.join(file_name(30));
        let len = std::fs::metadata(&newest).unwrap().len();
        std::fs::OpenOptions::new()
            .write(true)
            .open(&newest)
            .unwrap()
            .set_len(len / 2)
            .unwrap();
        let (c, skipped) = latest(&dir).unwrap();
        assert_eq!(c.header.step, 20);
        assert_eq!(skipped.len(), 1);
        assert!(skipped[0].contains("checksum"), "{}", skipped[0]);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
