//! Many characters ticked in parallel.

use rayon::prelude::*;

use super::Character;

/// Fewest characters ticked per rayon task: a tick takes about a microsecond, so smaller tasks
/// would cost more in scheduling than they save; a crowd this small ticks on the calling thread.
pub(crate) const CHUNK_MIN: usize = 16;

/// Characters per task: a few tasks per thread (for load balance), at least [`CHUNK_MIN`].
fn chunk_len(n: usize) -> usize {
    n.div_ceil(4 * rayon::current_num_threads().max(1)).max(CHUNK_MIN)
}

/// A group of characters ticked together on the rayon thread pool. Each character is
/// independent; their events are read per character after the tick.
#[derive(Debug, Default)]
pub struct Crowd {
    /// The characters, in the caller's order.
    pub characters: Vec<Character>,
}

impl Crowd {
    /// A crowd of the given characters.
    #[must_use]
    pub fn new(characters: Vec<Character>) -> Self {
        Self { characters }
    }

    /// Ticks every character by `dt_s` in parallel (small crowds on the calling thread, larger
    /// ones in chunks of 16 or more characters per task).
    pub fn tick(&mut self, dt_s: f32) {
        if self.characters.len() <= CHUNK_MIN {
            for c in &mut self.characters {
                c.tick(dt_s);
            }
            return;
        }
        let chunk = chunk_len(self.characters.len());
        self.characters.par_chunks_mut(chunk).for_each(|cs| {
            for c in cs {
                c.tick(dt_s);
            }
        });
    }

    /// Ticks character `k` by `dt_s[k]` in parallel.
    ///
    /// # Panics
    /// If `dt_s.len() != self.characters.len()`.
    pub fn tick_each(&mut self, dt_s: &[f32]) {
        assert_eq!(dt_s.len(), self.characters.len(), "one dt per character");
        if self.characters.len() <= CHUNK_MIN {
            for (c, &dt) in self.characters.iter_mut().zip(dt_s) {
                c.tick(dt);
            }
            return;
        }
        let chunk = chunk_len(self.characters.len());
        self.characters.par_chunks_mut(chunk).zip(dt_s.par_chunks(chunk)).for_each(|(cs, dts)| {
            for (c, &dt) in cs.iter_mut().zip(dts) {
                c.tick(dt);
            }
        });
    }
}
