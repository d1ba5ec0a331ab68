//! Checkpoints: a versioned, checksummed file holding the whole [`State`] of a [`World`], bodies'
//! shapes included.
//!
//! # Format (version 3)
//! ```text
//! offset  size  content
//! 0       8     magic b"DEMCKPT\0"
//! 8       4     format version, u32 little-endian (= 3)
//! 12      8     payload length in bytes, u64 little-endian
//! 20      8     FNV-1a 64 checksum of the payload, u64 little-endian
//! 28      ...   payload: (engine version, state) in postcard's serde format
//! ```
//! The payload is the [`State`] as serde sees it, written by `postcard` (its wire format is
//! specified and stable since postcard 1.0): integers as varints, every f64 as its 8 IEEE-754
//! bytes, so a restart is bitwise exact. Chosen over bincode, whose development has stopped, and
//! over a hand-written layout, which had to be kept in step with every field by hand and left the
//! shapes out. The shapes' derived data (a mesh's hierarchy, a disc's cross-section) is rebuilt,
//! and every parameter validated, on reading.
//!
//! Any single flipped byte is detected: in the header by the magic, version or length check, in the
//! payload by the checksum (see [`crate::hash`]). After decoding, the state is checked for
//! consistency (array lengths, material ids, the neighbour list's structure, body parameters).
//! The file is written to `path.tmp` and renamed, so an interrupted write leaves the previous
//! checkpoint intact.
use crate::error::{DemError, DemResult};
use crate::hash::fnv1a64;
use crate::state::State;
use crate::world::World;
use serde::Serialize;
use std::path::Path;

/// Magic bytes at the start of every checkpoint.
pub const MAGIC: &[u8; 8] = b"DEMCKPT\0";
/// Current format version. 1: the hand-written layout of engine 0.1, no longer read. 2: the postcard
/// payload before periodic boundaries and frozen particles were added to the state; written until
/// engine 0.3 with either layout, so it is read when it decodes as today's and refused with a
/// message saying so when it does not. 3: today's state.
pub const FORMAT_VERSION: u32 = 3;
/// The oldest version read.
const OLDEST_READ: u32 = 2;
const HEADER: usize = 28;

fn bad(s: impl Into<String>) -> DemError {
    DemError::BadCheckpoint(s.into())
}

#[derive(Serialize)]
struct PayloadRef<'a> {
    engine: &'a str,
    state: &'a State,
}

/// The checkpoint file of a state.
pub fn encode(state: &State) -> DemResult<Vec<u8>> {
    let payload = postcard::to_stdvec(&PayloadRef {
        engine: crate::VERSION,
        state,
    })
    .map_err(|e| DemError::Io(format!("encoding the checkpoint: {e}")))?;
    let mut file = Vec::with_capacity(HEADER + payload.len());
    file.extend_from_slice(MAGIC);
    file.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    file.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    file.extend_from_slice(&fnv1a64(&payload).to_le_bytes());
    file.extend_from_slice(&payload);
    Ok(file)
}

/// The state in a checkpoint file's bytes, verified and checked.
pub fn decode(bytes: &[u8]) -> DemResult<State> {
    if bytes.len() < HEADER || &bytes[0..8] != MAGIC {
        return Err(bad("not a dem checkpoint (magic bytes)"));
    }
    let version = u32::from_le_bytes(bytes[8..12].try_into().unwrap());
    if !(OLDEST_READ..=FORMAT_VERSION).contains(&version) {
        return Err(bad(format!(
            "format version {version}, this engine reads {OLDEST_READ} to {FORMAT_VERSION}"
        )));
    }
    let len = u64::from_le_bytes(bytes[12..20].try_into().unwrap());
    if len != (bytes.len() - HEADER) as u64 {
        return Err(bad(format!(
            "payload length {len} but the file holds {}",
            bytes.len() - HEADER
        )));
    }
    let sum = u64::from_le_bytes(bytes[20..28].try_into().unwrap());
    let payload = &bytes[HEADER..];
    if fnv1a64(payload) != sum {
        return Err(bad("checksum mismatch (corrupted file)"));
    }
    let ((_engine, state), rest): ((String, State), _) =
        postcard::take_from_bytes(payload).map_err(|e| {
            if version < FORMAT_VERSION {
                bad(format!(
                    "format version {version} written by an engine before periodic boundaries and \
                     frozen particles ({e}): this engine cannot read it; prepare the bed or run again"
                ))
            } else {
                bad(format!("payload: {e}"))
            }
        })?;
    if !rest.is_empty() {
        return Err(bad(format!("{} bytes left after the payload", rest.len())));
    }
    check(&state)?;
    Ok(state)
}

/// Consistency of a decoded state (a checkpoint written by this engine always passes).
fn check(s: &State) -> DemResult<()> {
    let as_bad = |e: DemError| bad(e.to_string());
    s.validate_setup().map_err(as_bad)?;
    let p = &s.particles;
    let n = p.len();
    if !p.consistent() {
        return Err(bad("particle arrays of different lengths"));
    }
    let nm = s.materials.len();
    if p.mat.iter().any(|&m| m as usize >= nm) {
        return Err(bad("particle material out of range"));
    }
    if p.id.iter().any(|&id| id >= s.next_id) {
        return Err(bad("particle id not below the next id"));
    }
    for (k, b) in s.bodies.iter().enumerate() {
        b.validate().map_err(|e| bad(format!("body {k}: {e}")))?;
        if b.material as usize >= nm {
            return Err(bad(format!("body {k}: material out of range")));
        }
    }
    s.contacts.validate(n, s.next_id, s.bodies.len())
}

impl World {
    /// Write the whole state to `path` (via `path.tmp` and a rename).
    pub fn save_checkpoint(&self, path: impl AsRef<Path>) -> DemResult<()> {
        let path = path.as_ref();
        let file = encode(&self.state)?;
        let mut tmp = path.as_os_str().to_owned();
        tmp.push(".tmp");
        std::fs::write(&tmp, &file)?;
        std::fs::rename(&tmp, path)?;
        Ok(())
    }

    /// Replace this world's whole state (particles, bodies with their shapes, materials, contact
    /// history, time) by a checkpoint's. The number of threads is kept. Continuing is bitwise
    /// identical to the run that wrote it.
    pub fn load_checkpoint(&mut self, path: impl AsRef<Path>) -> DemResult<()> {
        self.state = read(path.as_ref())?;
        self.pipe.sync(&self.state);
        Ok(())
    }

    /// A world (serial) from a checkpoint.
    pub fn from_checkpoint(path: impl AsRef<Path>) -> DemResult<World> {
        Ok(World::from_state(read(path.as_ref())?))
    }
}

fn read(path: &Path) -> DemResult<State> {
    let bytes = std::fs::read(path).map_err(|e| bad(format!("{}: {e}", path.display())))?;
    decode(&bytes)
}
