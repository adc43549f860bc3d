//! An advection step allocates nothing once the advector's buffer is sized.
//!
//! A counting global allocator that counts only on tracked threads: the test's own thread
//! and, for the parallel path, rayon's workers (the test harness's threads are ignored).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

use stiff::advection::{AdvectionOptions, AdvectionScheme, Advector, DoubleGyre, Parallelism, Tracers};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);
thread_local! {
    static TRACKED: Cell<bool> = const { Cell::new(false) };
}

fn count() {
    if TRACKED.try_with(|t| t.get()).unwrap_or(false) {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

#[test]
fn steady_state_steps_do_not_allocate() {
    TRACKED.with(|t| t.set(true));
    #[cfg(feature = "rayon")]
    rayon::broadcast(|_| TRACKED.with(|t| t.set(true)));
    let gyre = DoubleGyre::shadden2005();
    let pts: Vec<[f64; 3]> = (0..10_000).map(|i| [(i % 200) as f64 / 100.0, (i / 200) as f64 / 50.0, 0.0]).collect();
    for &scheme in AdvectionScheme::ALL {
        for parallelism in [Parallelism::Sequential, Parallelism::Rayon] {
            let mut tr = Tracers::from_points(0.0, &pts).unwrap();
            let opts = AdvectionOptions::default().scheme(scheme).parallelism(parallelism);
            let mut adv = Advector::with_options(opts);
            adv.step(&gyre, &mut tr, 0.01).unwrap(); // sizes the buffer
            let before = ALLOCATIONS.load(Ordering::SeqCst);
            adv.run(&gyre, &mut tr, 0.01, 5).unwrap();
            let during = ALLOCATIONS.load(Ordering::SeqCst) - before;
            assert_eq!(during, 0, "{scheme} ({parallelism:?}) allocated {during} times");
        }
    }
}
