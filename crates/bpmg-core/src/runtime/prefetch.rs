//! Software prefetch of a character's state, for crowds.
//!
//! A crowd of thousands of characters does not fit in cache: each tick first touches a
//! character's buffers (its cursors, locks, offsets, pose) in a dozen separate heap blocks, and
//! each first touch waits for memory. [`Character::prefetch`](super::Character::prefetch) asks
//! for those lines while the previous character ticks, so the waits overlap with its work.
//!
//! Prefetching reads nothing and writes nothing: it is a hint, and the one place in the crate
//! that needs `unsafe` (the intrinsic takes a raw pointer, which it never dereferences).

/// Bytes in a cache line.
const LINE: usize = 64;

/// Most lines [`slice`] asks for per buffer (a pose of 128 joints' model transforms).
const MAX_LINES: usize = 96;

/// Asks the CPU to bring the cache lines of `data` (up to [`MAX_LINES`]) into cache.
#[inline]
pub(crate) fn slice<T>(data: &[T]) {
    let bytes = std::mem::size_of_val(data);
    let start = data.as_ptr().cast::<u8>();
    let mut at = 0;
    let mut lines = 0;
    while at < bytes && lines < MAX_LINES {
        line(start.wrapping_add(at));
        at += LINE;
        lines += 1;
    }
    if bytes > 0 {
        // The last byte's line, where `data` does not start on a line boundary.
        line(start.wrapping_add(bytes - 1));
    }
}

#[cfg(target_arch = "x86_64")]
#[inline]
#[allow(unsafe_code)]
fn line(p: *const u8) {
    use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
    // SAFETY: `_mm_prefetch` is a hint that never dereferences its pointer (it cannot fault,
    // whatever the address), and SSE, its only requirement, is part of x86_64's baseline.
    unsafe { _mm_prefetch::<_MM_HINT_T0>(p.cast::<i8>()) }
}

#[cfg(not(target_arch = "x86_64"))]
#[inline]
fn line(_: *const u8) {}
