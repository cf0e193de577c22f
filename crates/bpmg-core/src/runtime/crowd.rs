//! Many characters ticked in parallel.

use rayon::prelude::*;

use super::Character;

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

    /// Ticks every character by `dt_s` in parallel.
    pub fn tick(&mut self, dt_s: f32) {
        self.characters.par_iter_mut().for_each(|c| {
            c.tick(dt_s);
        });
    }

    /// Ticks character `k` by `dt_s[k]` in parallel.
    ///
    /// # Panics
    /// If `dt_s.len() != self.characters.len()`.
    pub fn tick_each(&mut self, dt_s: &[f32]) {
        assert_eq!(dt_s.len(), self.characters.len(), "one dt per character");
        self.characters.par_iter_mut().zip(dt_s.par_iter()).for_each(|(c, &dt)| {
            c.tick(dt);
        });
    }
}
