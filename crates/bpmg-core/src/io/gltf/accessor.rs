//! The byte level of glTF: the GLB container, buffers (`data:` URIs, external files, the GLB
//! binary chunk) and accessors, all with bounds checked here rather than trusted to the `gltf`
//! crate, whose reader slices buffers without checking.

use std::path::Path;

use gltf::json;
use json::accessor::{ComponentType, Type};

use super::gltf_error;
use crate::error::LoadError;
use crate::limits::MAX_VALUES;

const GLB_MAGIC: &[u8; 4] = b"glTF";
const CHUNK_JSON: u32 = 0x4E4F_534A;
const CHUNK_BIN: u32 = 0x004E_4942;

/// True when `bytes` starts like a GLB file.
pub(super) fn is_glb(bytes: &[u8]) -> bool {
    bytes.starts_with(GLB_MAGIC)
}

fn u32_at(bytes: &[u8], at: usize) -> Option<u32> {
    let b = bytes.get(at..at.checked_add(4)?)?;
    Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
}

/// Splits a GLB file into its JSON chunk and optional binary chunk. Done here because
/// `gltf::binary::Glb::from_slice` underflows on a header length below 12.
pub(super) fn split_glb<'a>(bytes: &'a [u8], path: &Path) -> Result<(&'a [u8], Option<&'a [u8]>), LoadError> {
    let err = |m: String| gltf_error(path, format!("malformed GLB: {m}"));
    if !is_glb(bytes) {
        return Err(err("the file does not start with the magic `glTF`".into()));
    }
    let (Some(version), Some(length)) = (u32_at(bytes, 4), u32_at(bytes, 8)) else {
        return Err(err(format!("the 12-byte header is truncated ({} bytes)", bytes.len())));
    };
    if version != 2 {
        return Err(err(format!("container version {version}, only version 2 is supported")));
    }
    let length = length as usize;
    if length < 20 || length > bytes.len() {
        return Err(err(format!(
            "the header gives a length of {length} bytes but the file has {}",
            bytes.len()
        )));
    }
    let body = &bytes[..length];
    let mut at = 12;
    let mut json = None;
    let mut bin = None;
    while at < body.len() {
        let (Some(chunk_len), Some(kind)) = (u32_at(body, at), u32_at(body, at + 4)) else {
            return Err(err(format!("chunk header at byte {at} is truncated")));
        };
        let start = at + 8;
        let end = start.checked_add(chunk_len as usize).filter(|&e| e <= body.len());
        let Some(end) = end else {
            return Err(err(format!(
                "chunk at byte {at} claims {chunk_len} bytes, past the end of the file"
            )));
        };
        let data = &body[start..end];
        match kind {
            CHUNK_JSON if json.is_none() && at == 12 => json = Some(data),
            CHUNK_JSON => return Err(err("more than one JSON chunk, or the JSON chunk is not first".into())),
            CHUNK_BIN if bin.is_none() && json.is_some() => bin = Some(data),
            CHUNK_BIN => return Err(err("a second binary chunk, or a binary chunk before the JSON".into())),
            // Unknown chunk types must be ignored (glTF 2.0, section 4.4.3.1).
            _ => {}
        }
        // Chunks start on 4-byte boundaries.
        at = end.div_ceil(4) * 4;
    }
    let json = json.ok_or_else(|| err("no JSON chunk".into()))?;
    Ok((json, bin))
}

/// Decodes standard base64 (RFC 4648, padding optional, no line breaks).
fn decode_base64(text: &str) -> Option<Vec<u8>> {
    fn value(c: u8) -> Option<u32> {
        Some(u32::from(match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' | b'-' => 62,
            b'/' | b'_' => 63,
            _ => return None,
        }))
    }
    let body = text.trim_end_matches('=').as_bytes();
    if body.len() % 4 == 1 {
        return None;
    }
    let mut out = Vec::with_capacity(body.len() / 4 * 3 + 2);
    for group in body.chunks(4) {
        let mut acc = 0u32;
        for &c in group {
            acc = (acc << 6) | value(c)?;
        }
        acc <<= 6 * (4 - group.len() as u32);
        let bytes = acc.to_be_bytes();
        out.extend_from_slice(&bytes[1..group.len()]);
    }
    Some(out)
}

/// Decodes `%XX` escapes of a relative URI reference into a path.
fn percent_decode(uri: &str) -> Option<String> {
    let bytes = uri.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = std::str::from_utf8(bytes.get(i + 1..i + 3)?).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

/// Loads every buffer of the document, checking that each holds at least its `byteLength`.
pub(super) fn load_buffers(
    root: &json::Root,
    blob: Option<&[u8]>,
    base_dir: Option<&Path>,
    path: &Path,
) -> Result<Vec<Vec<u8>>, LoadError> {
    let mut buffers = Vec::with_capacity(root.buffers.len());
    for (index, buffer) in root.buffers.iter().enumerate() {
        let err = |m: String| gltf_error(path, format!("buffer {index}: {m}"));
        let mut data = match buffer.uri.as_deref() {
            None if index == 0 => {
                blob.ok_or_else(|| err("has no URI and the file has no GLB binary chunk".into()))?.to_vec()
            }
            None => return Err(err("has no URI (only buffer 0 of a GLB file may omit it)".into())),
            Some(uri) if uri.starts_with("data:") => {
                let (header, payload) =
                    uri.split_once(',').ok_or_else(|| err("data: URI without a `,`".into()))?;
                if !header.ends_with(";base64") {
                    return Err(err("data: URI is not base64-encoded".into()));
                }
                decode_base64(payload).ok_or_else(|| err("data: URI holds invalid base64".into()))?
            }
            Some(uri) => {
                let Some(base) = base_dir else {
                    return Err(err(format!(
                        "refers to the external file `{uri}` but no base folder was given"
                    )));
                };
                if uri.contains("://") {
                    return Err(err(format!("refers to `{uri}`; only relative file URIs are read")));
                }
                let relative =
                    percent_decode(uri).ok_or_else(|| err(format!("URI `{uri}` has a bad %-escape")))?;
                crate::io::read_bytes(&base.join(relative))?
            }
        };
        let wanted = buffer.byte_length.0;
        if (data.len() as u64) < wanted {
            return Err(err(format!("byteLength is {wanted} but only {} bytes are present", data.len())));
        }
        data.truncate(wanted as usize);
        buffers.push(data);
    }
    Ok(buffers)
}

/// Number of components of an accessor element type.
fn components(ty: Type) -> usize {
    match ty {
        Type::Scalar => 1,
        Type::Vec2 => 2,
        Type::Vec3 => 3,
        Type::Vec4 | Type::Mat2 => 4,
        Type::Mat3 => 9,
        Type::Mat4 => 16,
    }
}

/// The bytes of one buffer view, with an element stride of `element_size` unless the view
/// gives its own.
fn view_bytes<'a>(
    root: &json::Root,
    buffers: &'a [Vec<u8>],
    view_index: usize,
    element_size: usize,
) -> Result<(&'a [u8], usize), String> {
    let view =
        root.buffer_views.get(view_index).ok_or_else(|| format!("bufferView {view_index} does not exist"))?;
    let buffer = buffers
        .get(view.buffer.value())
        .ok_or_else(|| format!("bufferView {view_index} names missing buffer {}", view.buffer.value()))?;
    let start = view.byte_offset.map_or(0, |o| o.0);
    let end =
        start.checked_add(view.byte_length.0).filter(|&e| e <= buffer.len() as u64).ok_or_else(|| {
            format!(
                "bufferView {view_index} runs past the end of buffer {} ({} bytes)",
                view.buffer.value(),
                buffer.len()
            )
        })?;
    let stride = view.byte_stride.map_or(element_size, |s| s.0);
    if stride < element_size {
        return Err(format!(
            "bufferView {view_index} has byteStride {stride}, less than an element ({element_size})"
        ));
    }
    Ok((&buffer[start as usize..end as usize], stride))
}

/// Reads `count` elements of `n` components of type `component` starting at `offset` in `bytes`
/// with `stride`, appending them (as f32, normalised when asked) to `out`.
#[allow(clippy::too_many_arguments)] // one call per layout field of the accessor
fn decode(
    bytes: &[u8],
    offset: usize,
    stride: usize,
    count: usize,
    n: usize,
    component: ComponentType,
    normalized: bool,
    out: &mut Vec<f32>,
) -> Result<(), String> {
    let size = component_size(component);
    if count == 0 {
        return Ok(());
    }
    let last = (count - 1)
        .checked_mul(stride)
        .and_then(|v| v.checked_add(offset))
        .and_then(|v| v.checked_add(n * size))
        .filter(|&e| e <= bytes.len());
    if last.is_none() {
        return Err(format!(
            "{count} elements from byte {offset} do not fit in the {} bytes of its bufferView",
            bytes.len()
        ));
    }
    for e in 0..count {
        let base = offset + e * stride;
        for c in 0..n {
            let b = &bytes[base + c * size..base + (c + 1) * size];
            out.push(component_value(b, component, normalized));
        }
    }
    Ok(())
}

fn component_size(component: ComponentType) -> usize {
    match component {
        ComponentType::I8 | ComponentType::U8 => 1,
        ComponentType::I16 | ComponentType::U16 => 2,
        ComponentType::U32 | ComponentType::F32 => 4,
    }
}

/// One component as f32; normalised integers map to [0, 1] or [-1, 1] (glTF 2.0, 3.11).
fn component_value(b: &[u8], component: ComponentType, normalized: bool) -> f32 {
    match (component, normalized) {
        (ComponentType::F32, _) => f32::from_le_bytes([b[0], b[1], b[2], b[3]]),
        (ComponentType::I8, true) => (f32::from(b[0] as i8) / 127.0).max(-1.0),
        (ComponentType::I8, false) => f32::from(b[0] as i8),
        (ComponentType::U8, true) => f32::from(b[0]) / 255.0,
        (ComponentType::U8, false) => f32::from(b[0]),
        (ComponentType::I16, true) => (f32::from(i16::from_le_bytes([b[0], b[1]])) / 32767.0).max(-1.0),
        (ComponentType::I16, false) => f32::from(i16::from_le_bytes([b[0], b[1]])),
        (ComponentType::U16, true) => f32::from(u16::from_le_bytes([b[0], b[1]])) / 65535.0,
        (ComponentType::U16, false) => f32::from(u16::from_le_bytes([b[0], b[1]])),
        (ComponentType::U32, true) => {
            (f64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]])) / 4_294_967_295.0) as f32
        }
        (ComponentType::U32, false) => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f32,
    }
}

/// Reads accessor `index` as f32 values (`count × components`, element-major), checking that
/// its type is one of `types` and its component type one of `allowed`. Sparse accessors and
/// accessors without a bufferView (all zeros) are supported.
pub(super) fn read_f32(
    root: &json::Root,
    buffers: &[Vec<u8>],
    index: usize,
    types: &[Type],
    allowed: &[ComponentType],
) -> Result<(Vec<f32>, usize), String> {
    let accessor = root.accessors.get(index).ok_or_else(|| format!("accessor {index} does not exist"))?;
    let json::validation::Checked::Valid(ty) = accessor.type_ else {
        return Err(format!("accessor {index} has an invalid type"));
    };
    let json::validation::Checked::Valid(json::accessor::GenericComponentType(component)) =
        accessor.component_type
    else {
        return Err(format!("accessor {index} has an invalid componentType"));
    };
    if !types.contains(&ty) {
        return Err(format!("accessor {index} is {ty:?}, expected one of {types:?}"));
    }
    if !allowed.contains(&component) {
        return Err(format!(
            "accessor {index} has components of type {component:?}, expected one of {allowed:?}"
        ));
    }
    let n = components(ty);
    let count = usize::try_from(accessor.count.0).ok().filter(|&c| c.saturating_mul(n) <= MAX_VALUES);
    let Some(count) = count else {
        return Err(format!("accessor {index} has {} elements, more than the limit", accessor.count.0));
    };
    let element = n * component_size(component);
    let mut out = Vec::with_capacity(count * n);
    match accessor.buffer_view {
        Some(view) => {
            let (bytes, stride) = view_bytes(root, buffers, view.value(), element)?;
            let offset = usize::try_from(accessor.byte_offset.map_or(0, |o| o.0)).unwrap_or(usize::MAX);
            decode(bytes, offset, stride, count, n, component, accessor.normalized, &mut out)
                .map_err(|m| format!("accessor {index}: {m}"))?;
        }
        None => out.resize(count * n, 0.0),
    }
    if let Some(sparse) = &accessor.sparse {
        apply_sparse(root, buffers, index, sparse, n, component, accessor.normalized, &mut out)?;
    }
    Ok((out, n))
}

#[allow(clippy::too_many_arguments)]
fn apply_sparse(
    root: &json::Root,
    buffers: &[Vec<u8>],
    index: usize,
    sparse: &json::accessor::sparse::Sparse,
    n: usize,
    component: ComponentType,
    normalized: bool,
    out: &mut [f32],
) -> Result<(), String> {
    let count = usize::try_from(sparse.count.0).ok().filter(|&c| c.saturating_mul(n) <= out.len());
    let Some(count) = count else {
        return Err(format!("accessor {index}: sparse count {} exceeds the accessor", sparse.count.0));
    };
    let json::validation::Checked::Valid(json::accessor::IndexComponentType(index_type)) =
        sparse.indices.component_type
    else {
        return Err(format!("accessor {index}: invalid sparse index type"));
    };
    let index_size = component_size(index_type);
    let (bytes, _) = view_bytes(root, buffers, sparse.indices.buffer_view.value(), index_size)?;
    let offset = usize::try_from(sparse.indices.byte_offset.0).unwrap_or(usize::MAX);
    let mut indices = Vec::with_capacity(count);
    decode(bytes, offset, index_size, count, 1, index_type, false, &mut indices)
        .map_err(|m| format!("accessor {index} sparse indices: {m}"))?;
    let element = n * component_size(component);
    let (bytes, _) = view_bytes(root, buffers, sparse.values.buffer_view.value(), element)?;
    let offset = usize::try_from(sparse.values.byte_offset.0).unwrap_or(usize::MAX);
    let mut values = Vec::with_capacity(count * n);
    decode(bytes, offset, element, count, n, component, normalized, &mut values)
        .map_err(|m| format!("accessor {index} sparse values: {m}"))?;
    let elements = out.len() / n;
    for (k, &target) in indices.iter().enumerate() {
        // Indices go through f32, exact below 2^24: far beyond any animation accessor, and an
        // inexact index still lands inside the checked range.
        let target = target as usize;
        if target >= elements {
            return Err(format!(
                "accessor {index}: sparse index {target} is out of range ({elements} elements)"
            ));
        }
        out[target * n..(target + 1) * n].copy_from_slice(&values[k * n..(k + 1) * n]);
    }
    Ok(())
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // a failed unwrap is a failed test
mod tests {
    use super::*;

    #[test]
    fn base64_decodes_with_and_without_padding() {
        assert_eq!(decode_base64("aGVsbG8=").as_deref(), Some(&b"hello"[..]));
        assert_eq!(decode_base64("aGVsbG8").as_deref(), Some(&b"hello"[..]));
        assert_eq!(decode_base64("AAECAw==").as_deref(), Some(&[0u8, 1, 2, 3][..]));
        assert_eq!(decode_base64("").as_deref(), Some(&[][..]));
        assert!(decode_base64("a").is_none());
        assert!(decode_base64("ab$d").is_none());
    }

    #[test]
    fn percent_decoding() {
        assert_eq!(percent_decode("my%20file.bin").as_deref(), Some("my file.bin"));
        assert!(percent_decode("bad%2").is_none());
        assert!(percent_decode("bad%zz").is_none());
    }

    #[test]
    fn glb_split_rejects_bad_headers() {
        let p = Path::new("x.glb");
        assert!(split_glb(b"glTF", p).is_err());
        let mut short = b"glTF".to_vec();
        short.extend_from_slice(&2u32.to_le_bytes());
        short.extend_from_slice(&3u32.to_le_bytes());
        assert!(split_glb(&short, p).is_err(), "length below the header size");
        let mut ok = short.clone();
        ok.truncate(8);
        ok.extend_from_slice(&24u32.to_le_bytes());
        ok.extend_from_slice(&4u32.to_le_bytes());
        ok.extend_from_slice(&CHUNK_JSON.to_le_bytes());
        ok.extend_from_slice(b"{}  ");
        let (json, bin) = split_glb(&ok, p).expect("valid container");
        assert_eq!(json, b"{}  ");
        assert!(bin.is_none());
        let mut huge = ok.clone();
        huge[12..16].copy_from_slice(&u32::MAX.to_le_bytes());
        assert!(split_glb(&huge, p).is_err(), "chunk longer than the file");
    }
}
