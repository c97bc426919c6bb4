//! Range sensor: reveals obstacles whose unsafe disc comes within range, and remembers them.

use crate::scenario::{Point, dist};

/// A range sensor with memory.
#[derive(Debug, Clone, PartialEq)]
pub struct Sensor {
    /// Range ρ, metres (from the vehicle to the unsafe-disc edge). Default 5.
    pub range: f64,
    seen: Vec<bool>,
}

impl Sensor {
    /// A sensor of range `range` over `n` obstacles, none seen yet.
    pub fn new(range: f64, n: usize) -> Self {
        Self {
            range,
            seen: vec![false; n],
        }
    }

    /// Senses from `position`; returns true when a new obstacle was revealed. `obstacles` are the
    /// positions the sensor reports.
    pub fn sense(&mut self, position: Point, obstacles: &[Point], unsafe_radius: f64) -> bool {
        let mut new = false;
        self.sense_each(position, obstacles, unsafe_radius, |_| new = true);
        new
    }

    /// Senses from `position` and calls `revealed` with the index of each obstacle seen for the
    /// first time, in index order.
    pub fn sense_each(
        &mut self,
        position: Point,
        obstacles: &[Point],
        unsafe_radius: f64,
        mut revealed: impl FnMut(usize),
    ) {
        for (i, o) in obstacles.iter().enumerate() {
            if !self.seen[i] && dist(position, *o) - unsafe_radius <= self.range {
                self.seen[i] = true;
                revealed(i);
            }
        }
    }

    /// Indices of the obstacles seen so far.
    pub fn seen(&self) -> impl Iterator<Item = usize> + '_ {
        self.seen
            .iter()
            .enumerate()
            .filter(|(_, s)| **s)
            .map(|(i, _)| i)
    }
}
