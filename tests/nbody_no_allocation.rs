//! All-pairs forces reuse their chunk buffers: after a warm-up evaluation, evaluating
//! gravitation and Coulomb forces and energies sequentially allocates nothing (counted through
//! a global allocator that records every allocation on this thread; the rayon path runs
//! chunks on other threads, whose allocations this counter would not see, so only the
//! sequential path is checked).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use stiff::force::{Coulomb, Force, Gravitation, Parallelism};
use stiff::nbody::ClusterOptions;

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

// SAFETY: delegates to the system allocator; the counter is a thread-local Cell.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|a| a.set(a.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.with(|a| a.set(a.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations_during(f: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.with(Cell::get);
    f();
    ALLOCATIONS.with(Cell::get) - before
}

#[test]
fn the_counter_sees_allocations() {
    assert_eq!(allocations_during(|| drop(std::hint::black_box(vec![1u8; 16]))), 1);
}

#[test]
fn sequential_all_pairs_evaluation_does_not_allocate() {
    let n = 500;
    let bodies = ClusterOptions::default().n(n).bodies::<3>().unwrap();
    let charges: Vec<f64> = (0..n).map(|i| if i % 3 == 0 { 0.0 } else { 1.0 - (i % 2) as f64 * 2.0 }).collect();
    let forces: Vec<Box<dyn Force<3>>> = vec![
        Box::new(Gravitation::new(1.0, 0.01).with_parallelism(Parallelism::Sequential)),
        Box::new(Coulomb::new(1.0, 0.01, charges).with_parallelism(Parallelism::Sequential)),
    ];
    let mut sys = bodies.system(forces).unwrap();
    let (x, v) = (sys.state().positions_flat().to_vec(), sys.state().velocities_flat().to_vec());
    let mut f = vec![0.0; x.len()];
    let model = sys.model_mut();
    model.eval_forces(0.0, &x, &v, &mut f);
    let allocations = allocations_during(|| {
        for _ in 0..3 {
            model.eval_forces(0.0, &x, &v, &mut f);
            std::hint::black_box(model.potential_energy(0.0, &x, &v));
        }
    });
    assert_eq!(allocations, 0);
}
