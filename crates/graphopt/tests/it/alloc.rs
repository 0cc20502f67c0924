//! Re-optimizing a graph through a [`graphopt::Workspace`] allocates nothing.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use graphopt::math::Vector3;
use graphopt::testing::{point_tree, se2_grid};
use graphopt::{LinearSolver, LinearSolverKind, Params, Se2, Workspace};

struct Counting;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static COUNT: Cell<usize> = const { Cell::new(0) };
}

// SAFETY: forwards to the system allocator; the counter is a thread-local Cell.
#[expect(unsafe_code, reason = "a counting global allocator needs `unsafe impl GlobalAlloc`")]
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.with(Cell::get) {
            COUNT.with(|c| c.set(c.get() + 1));
        }
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if COUNTING.with(Cell::get) {
            COUNT.with(|c| c.set(c.get() + 1));
        }
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// Allocations made by `f` on this thread.
fn allocations(f: impl FnOnce()) -> usize {
    COUNT.with(|c| c.set(0));
    COUNTING.with(|c| c.set(true));
    f();
    COUNTING.with(|c| c.set(false));
    COUNT.with(Cell::get)
}

#[test]
fn dense_reoptimization_allocates_nothing() {
    let mut s = point_tree(15, 0.05, 1);
    let initial: Vec<Vector3<f64>> =
        s.ids.iter().map(|&i| *s.graph.vertex::<Vector3<f64>>(i).unwrap()).collect();
    let mut ws = Workspace::new(&s.graph, LinearSolver::Auto).unwrap();
    assert_eq!(ws.linear_solver(), LinearSolverKind::Dense);
    ws.optimize(&mut s.graph, &Params::default()).unwrap();
    for (&i, p) in s.ids.iter().zip(&initial) {
        *s.graph.vertex_mut::<Vector3<f64>>(i).unwrap() = *p;
    }
    let mut iterations = 0;
    let n = allocations(|| {
        iterations = ws.optimize(&mut s.graph, &Params::default()).unwrap().iterations;
    });
    assert!(iterations > 0);
    assert_eq!(n, 0, "a warm dense optimization allocated {n} times");
}

#[test]
fn sparse_reoptimization_allocates_nothing() {
    let mut s = se2_grid(10, 10, 0.05, 0.01, 1);
    let initial: Vec<Se2> = s.ids.iter().map(|&i| *s.graph.vertex::<Se2>(i).unwrap()).collect();
    let mut ws = Workspace::new(&s.graph, LinearSolver::Sparse).unwrap();
    ws.optimize(&mut s.graph, &Params::default()).unwrap();
    for (&i, p) in s.ids.iter().zip(&initial) {
        *s.graph.vertex_mut::<Se2>(i).unwrap() = *p;
    }
    let n = allocations(|| {
        ws.optimize(&mut s.graph, &Params::default()).unwrap();
    });
    assert_eq!(n, 0, "a warm sparse optimization allocated {n} times");
}
