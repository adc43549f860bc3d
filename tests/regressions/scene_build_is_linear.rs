//! Building a scene was O(n²): every particle added to a `ParticleSystem` re-laid out the
//! whole state (`State::push` copies positions and velocities so that they stay contiguous),
//! 97 % of the time in a profile; a 1e6-particle chain never finished. The scene builder now
//! adds all particles in one batch (`ParticleSystem::add_batch`, one re-layout) and builds
//! error paths only for errors.
//!
//! Measured without timing: the bytes allocated on this thread while a chain is built,
//! stepped with symplectic Euler and with backward Euler (pattern, symbolic and numeric
//! factorization included) and written as JSON. Doubling n must about double them: the ratio
//! is 2.00 (chain) and 2.08 (cloth) now, and was 3.89 and 3.06 before the fix (the quadratic
//! re-layout dominated: Σ 48·k bytes over k < n in 3D).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use stiff::integrator::implicit::BackwardEuler;
use stiff::prelude::*;
use stiff::scene::library::{hanging_cloth, stiff_chain, ChainOptions, ClothOptions};
use stiff::scene::SceneFile;

struct CountingBytes;

thread_local! {
    static BYTES: Cell<usize> = const { Cell::new(0) };
}

// SAFETY: delegates to the system allocator; the counter is a thread-local Cell (const
// initialised, so counting never allocates).
unsafe impl GlobalAlloc for CountingBytes {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        BYTES.with(|b| b.set(b.get() + layout.size()));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        BYTES.with(|b| b.set(b.get() + new_size));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: CountingBytes = CountingBytes;

fn bytes_during(f: impl FnOnce()) -> usize {
    let before = BYTES.with(Cell::get);
    f();
    BYTES.with(Cell::get) - before
}

/// Build, one step of each scheme, and the JSON text of the scene.
fn build_step_write(scene: &SceneFile) {
    let (mut sys, run) = scene.build::<3>().unwrap();
    sys.step(&mut SymplecticEuler::default(), run.dt).unwrap();
    sys.step(&mut BackwardEuler::default(), run.dt).unwrap();
    std::hint::black_box(scene.to_json_string());
}

fn ratio(small: &SceneFile, large: &SceneFile) -> f64 {
    // A first run sizes lazily initialised globals, so that both measurements see the same.
    build_step_write(small);
    let (a, b) = (bytes_during(|| build_step_write(small)), bytes_during(|| build_step_write(large)));
    b as f64 / a as f64
}

#[test]
fn a_chain_costs_linear_memory_traffic() {
    let chain = |n| stiff_chain(&ChainOptions::default().n(n));
    let r = ratio(&chain(4000), &chain(8000));
    // Linear up to sorting in the pattern build (n log n would give 2·log(8000)/log(4000) = 2.17).
    assert!(r < 2.2, "bytes allocated grow by {r:.2}× when n doubles");
}

#[test]
fn a_cloth_costs_linear_memory_traffic() {
    let cloth = |n| hanging_cloth(&ClothOptions::default().n(n));
    // n² particles: 32² to 45² doubles the size (2025/1024 = 1.98). The factorization's fill
    // grows faster than linearly (nnz(L) ~ N log N with AMD on a grid), hence the looser bound.
    let r = ratio(&cloth(32), &cloth(45));
    assert!(r < 2.4, "bytes allocated grow by {r:.2}× when the particles double");
}
