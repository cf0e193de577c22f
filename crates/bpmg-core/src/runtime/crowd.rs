//! Many characters ticked in parallel, sharing search scratch.

use rayon::prelude::*;

use super::{Character, PlanSummary, RequestError, Steer};
use crate::search::Scratch;

/// Fewest characters ticked per rayon task: a tick takes about a microsecond, so smaller tasks
/// would cost more in scheduling than they save; a crowd this small ticks on the calling thread.
pub(crate) const CHUNK_MIN: usize = 16;

/// Tasks per rayon thread (for load balance).
const TASKS_PER_THREAD: usize = 4;

/// Characters per task: a few tasks per thread, at least [`CHUNK_MIN`].
fn chunk_len(n: usize) -> usize {
    n.div_ceil(TASKS_PER_THREAD * rayon::current_num_threads().max(1)).max(CHUNK_MIN)
}

/// Scratch for `tasks` parallel tasks from `pool` (grown once; a later, smaller tick reuses it).
fn lend(pool: &mut Vec<Option<Box<Scratch>>>, tasks: usize) -> &mut [Option<Box<Scratch>>] {
    if pool.len() < tasks {
        pool.resize_with(tasks, || Some(Box::default()));
    }
    &mut pool[..tasks]
}

/// Ticks `characters` one after another (character `k` by `dt(k)`), with the state of the
/// next characters asked into cache in a pipeline ([`Character::prefetch`]): while character
/// `k` ticks, the struct of `k + 3`, the buffers of `k + 2` (reading its struct, asked for a
/// character earlier), and the plan entries, plan paths and clip frames of `k + 1` (reading its
/// groups and cursors, asked for a character earlier; its paths wait on the plan entries asked
/// for just before them — a fourth stage for them measured no faster). In a crowd larger than
/// the cache the next characters' first touches of memory then overlap with this one's work
/// instead of waiting one after another.
fn tick_run(characters: &mut [Character], dt: impl Fn(usize) -> f32, scratch: &mut Option<Box<Scratch>>) {
    for k in 0..characters.len() {
        if let Some(c) = characters.get(k + 3) {
            super::prefetch::slice(std::slice::from_ref(c));
        }
        if let Some(c) = characters.get(k + 2) {
            c.prefetch_buffers();
        }
        if let Some(c) = characters.get(k + 1) {
            c.prefetch_plans();
            c.prefetch_paths();
            c.prefetch_frames();
        }
        characters[k].with_scratch(scratch, |c| {
            c.tick(dt(k));
        });
    }
}

/// A group of characters ticked together on the rayon thread pool. Each character is
/// independent; their events are read per character after the tick.
///
/// The crowd owns the search scratch its characters plan with — one per parallel task, at most
/// four per rayon thread however many characters there are — and drops the characters' own
/// (`swap_scratch(&mut None)`, [`Character::swap_scratch`]), so a character in a crowd holds only its own state (a few
/// KiB). Plan requests through [`request`](Self::request) to use the crowd's scratch.
#[derive(Debug, Default)]
pub struct Crowd {
    /// The characters, in the caller's order. A character pushed here keeps its own scratch
    /// until [`Crowd::new`] or [`swap_scratch`](Character::swap_scratch) drops it; the
    /// crowd's ticks use the crowd's scratch either way.
    pub characters: Vec<Character>,
    /// One scratch per task of the last parallel tick, then reused.
    scratch: Vec<Option<Box<Scratch>>>,
}

impl Crowd {
    /// A crowd of the given characters (their own scratch is dropped).
    #[must_use]
    pub fn new(mut characters: Vec<Character>) -> Self {
        for c in &mut characters {
            c.swap_scratch(&mut None);
        }
        Self { characters, scratch: Vec::new() }
    }

    /// Asks character `k` for `behaviour` with the crowd's scratch (see [`Character::request`]).
    ///
    /// # Panics
    /// If `k` is not below `characters.len()`.
    pub fn request(&mut self, k: usize, behaviour: &str) -> Result<PlanSummary, RequestError> {
        let scratch = &mut lend(&mut self.scratch, 1)[0];
        self.characters[k].with_scratch(scratch, |c| c.request(behaviour))
    }

    /// Steers character `k` toward `goal` (see [`Character::set_steer`]; `None` stops steering).
    /// The plans the goal needs are made in the crowd's ticks, with its scratch.
    ///
    /// # Panics
    /// If `k` is not below `characters.len()`.
    pub fn set_steer(&mut self, k: usize, goal: Option<Steer>) {
        self.characters[k].set_steer(goal);
    }

    /// Steers every character at once: character `k` toward `goal(k, &character)` (a crowd
    /// heading for one point, or each member its own way).
    pub fn steer_each(&mut self, mut goal: impl FnMut(usize, &Character) -> Option<Steer>) {
        for (k, c) in self.characters.iter_mut().enumerate() {
            let g = goal(k, c);
            c.set_steer(g);
        }
    }

    /// The scratch buffers the crowd holds: their count, and their heap bytes together. Both are
    /// bounded by the thread count, not by the number of characters.
    #[must_use]
    pub fn scratch_usage(&self) -> (usize, usize) {
        (self.scratch.len(), self.scratch.iter().flatten().map(|s| s.heap_bytes()).sum())
    }

    /// Ticks every character by `dt_s` in parallel (small crowds on the calling thread, larger
    /// ones in chunks of 16 or more characters per task).
    pub fn tick(&mut self, dt_s: f32) {
        let n = self.characters.len();
        if n <= CHUNK_MIN {
            let scratch = &mut lend(&mut self.scratch, 1)[0];
            tick_run(&mut self.characters, |_| dt_s, scratch);
            return;
        }
        let chunk = chunk_len(n);
        let scratch = lend(&mut self.scratch, n.div_ceil(chunk));
        self.characters
            .par_chunks_mut(chunk)
            .zip(scratch.par_iter_mut())
            .for_each(|(cs, s)| tick_run(cs, |_| dt_s, s));
    }

    /// Ticks character `k` by `dt_s[k]` in parallel.
    ///
    /// # Panics
    /// If `dt_s.len() != self.characters.len()`.
    pub fn tick_each(&mut self, dt_s: &[f32]) {
        assert_eq!(dt_s.len(), self.characters.len(), "one dt per character");
        let n = self.characters.len();
        if n <= CHUNK_MIN {
            let scratch = &mut lend(&mut self.scratch, 1)[0];
            tick_run(&mut self.characters, |k| dt_s[k], scratch);
            return;
        }
        let chunk = chunk_len(n);
        let scratch = lend(&mut self.scratch, n.div_ceil(chunk));
        self.characters
            .par_chunks_mut(chunk)
            .zip(dt_s.par_chunks(chunk))
            .zip(scratch.par_iter_mut())
            .for_each(|((cs, dts), s)| tick_run(cs, |k| dts[k], s));
    }
}
