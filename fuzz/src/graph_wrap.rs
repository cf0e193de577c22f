//! Wrapping a bare graph-file payload in a valid header and checksum, shared by the
//! `graph_file` fuzz target and `seed --wrap` (which turns a fuzz input into a regression file).

use bpmg_core::GraphSet;
use bpmg_core::graph::file::{FORMAT_VERSION, MAGIC};

/// FNV-1a, the checksum of the graph file format.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// `payload` as a file with a valid header and checksum (skeleton hash taken from the payload
/// when it decodes, so that the header and payload agree).
pub fn wrap(payload: &[u8]) -> Vec<u8> {
    let hash = postcard::from_bytes::<GraphSet>(payload).map_or(0, |s| s.skeleton_hash());
    let mut out = Vec::with_capacity(payload.len() + 36);
    out.extend_from_slice(&MAGIC);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&hash.to_le_bytes());
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(payload);
    out.extend_from_slice(&fnv1a(payload).to_le_bytes());
    out
}

/// The file a `graph_file` fuzz input stands for: the rest after the mode byte, wrapped when
/// the mode byte is odd.
pub fn file_of_input(data: &[u8]) -> Option<Vec<u8>> {
    let (&mode, rest) = data.split_first()?;
    Some(if mode & 1 == 0 { rest.to_vec() } else { wrap(rest) })
}
