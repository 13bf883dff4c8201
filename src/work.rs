//! Counts of the kernels' work: renders and the pixels they rasterise, edge maps, distance
//! transforms, HOG cells, coverage lookups and refinement (Levenberg–Marquardt) iterations.
//!
//! Time depends on the machine, its load and the target (native or wasm); the work does not: the
//! same inputs and seed give the same counts everywhere, so the counts say what a speed change
//! saved and the time per unit of work says how fast a kernel is on a target. The kernels add to
//! counters of their thread ([`add`]); a session ([`crate::session::Session::work`]) attributes
//! the difference across each of its units to the unit's stage. A session is stepped on one thread
//! (the CLI's, or the wasm module's only one), and nothing else counts on that thread meanwhile.

use std::cell::Cell;
use std::ops::{AddAssign, Sub};

/// What is counted.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kernel {
    /// Renders of a mesh (`Renderer::render_with`).
    Renders,
    /// Pixels rasterised: the covered pixels of every triangle drawn (overdraw counted).
    Pixels,
    /// Edge maps of renders.
    EdgeMaps,
    /// Distance transforms (of photos and of renders).
    DistanceTransforms,
    /// HOG cells computed (photo pyramids and renders).
    HogCells,
    /// Rendered edge pixels looked up in the photo's coverage maps.
    CoverageLookups,
    /// Refinement (Levenberg–Marquardt) iterations.
    LmIterations,
}

impl Kernel {
    /// Every counter, in [`Work`]'s order.
    pub const ALL: [Kernel; 7] = [
        Kernel::Renders,
        Kernel::Pixels,
        Kernel::EdgeMaps,
        Kernel::DistanceTransforms,
        Kernel::HogCells,
        Kernel::CoverageLookups,
        Kernel::LmIterations,
    ];

    /// The counter's name in JSON.
    pub fn name(self) -> &'static str {
        match self {
            Kernel::Renders => "renders",
            Kernel::Pixels => "pixels_rasterised",
            Kernel::EdgeMaps => "edge_maps",
            Kernel::DistanceTransforms => "distance_transforms",
            Kernel::HogCells => "hog_cells",
            Kernel::CoverageLookups => "coverage_lookups",
            Kernel::LmIterations => "lm_iterations",
        }
    }
}

/// A count per [`Kernel`] (indexed in [`Kernel::ALL`]'s order).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Work(pub [u64; 7]);

impl Work {
    /// The count of `k`.
    pub fn get(&self, k: Kernel) -> u64 {
        self.0[k as usize]
    }

    /// `(name, count)` per kernel.
    pub fn named(&self) -> impl Iterator<Item = (&'static str, u64)> + '_ {
        Kernel::ALL.iter().map(|&k| (k.name(), self.get(k)))
    }
}

impl AddAssign for Work {
    fn add_assign(&mut self, o: Work) {
        for (a, b) in self.0.iter_mut().zip(o.0) {
            *a += b;
        }
    }
}

impl Sub for Work {
    type Output = Work;
    fn sub(self, o: Work) -> Work {
        let mut out = self;
        for (a, b) in out.0.iter_mut().zip(o.0) {
            *a = a.wrapping_sub(b);
        }
        out
    }
}

thread_local! {
    static COUNTS: [Cell<u64>; 7] = const { [const { Cell::new(0) }; 7] };
}

/// Adds `n` to this thread's counter of `k`.
#[inline]
pub fn add(k: Kernel, n: u64) {
    COUNTS.with(|c| {
        let cell = &c[k as usize];
        cell.set(cell.get().wrapping_add(n));
    });
}

/// This thread's counters so far (they only grow: take differences).
pub fn snapshot() -> Work {
    COUNTS.with(|c| Work(std::array::from_fn(|i| c[i].get())))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_add_per_kernel_and_differences_isolate_a_span() {
        let a = snapshot();
        add(Kernel::Renders, 2);
        add(Kernel::Pixels, 300);
        add(Kernel::Renders, 1);
        let d = snapshot() - a;
        assert_eq!(d.get(Kernel::Renders), 3);
        assert_eq!(d.get(Kernel::Pixels), 300);
        assert_eq!(d.get(Kernel::HogCells), 0);
        let names: Vec<_> = d.named().map(|(n, _)| n).collect();
        assert_eq!(names.len(), 7);
        assert_eq!(names[1], "pixels_rasterised");
    }
}
