//! The stepping loop allocates nothing: a counting global allocator sees no allocation in
//! 1000 macro steps, neither with the plain-Rust mock components (the execution layer
//! alone) nor with the C test FMUs imported through FMI 2.0 and FMI 3.0 (the import layer:
//! value-reference checks, type grouping of mixed Integer lists, conversion buffers).
//!
//! Only allocations made on the thread that counts are counted (told apart by the address
//! of a thread-local, which no other live thread shares), so the other tests of this binary
//! and the harness's threads do not disturb the figure. (The FMUs' own C allocations go
//! to libc directly and are not seen; they are not the master's.)

mod import_support;

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use exocosim::algorithm::Algorithm;
use exocosim::execution::{Execution, ExecutionConfig};
use exocosim::system::mock::{MockLoader, chain_ssd, write_temp_ssd};
use exocosim::system::{self, FmuLoader};
use import_support::{FMI2, FMI3, fmu_path, test_fmus};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);
/// The address of the counting thread's [`MARK`] (0: nobody counts).
static COUNTING_THREAD: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    static MARK: u8 = const { 0 };
}

fn this_thread() -> usize {
    // `try_with`: the thread-local may already be gone while a thread shuts down.
    MARK.try_with(|m| std::ptr::from_ref(m) as usize)
        .unwrap_or(usize::MAX)
}

fn note() {
    if COUNTING_THREAD.load(Ordering::Relaxed) == this_thread() {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
    }
}

// SAFETY: forwards to the system allocator unchanged; counting has no effect on memory.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note();
        // SAFETY: the caller's layout, forwarded.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note();
        // SAFETY: the caller's layout, forwarded.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note();
        // SAFETY: the caller's block and layout, forwarded.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: the caller's block and layout, forwarded.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations made on this thread while `f` runs.
fn allocations_in(f: impl FnOnce()) -> usize {
    static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());
    let _only_counter = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    COUNTING_THREAD.store(this_thread(), Ordering::SeqCst);
    f();
    COUNTING_THREAD.store(0, Ordering::SeqCst);
    ALLOCATIONS.load(Ordering::Relaxed) - before
}

fn config(algorithm: Algorithm) -> ExecutionConfig {
    ExecutionConfig {
        step_size: Some(1e-3),
        stop_time: Some(100.0),
        algorithm,
        ..ExecutionConfig::default()
    }
}

/// 1000 macro steps after 10 warm-up steps (buffers reach their size in the first one).
fn allocations_per_1000_steps(exec: &mut Execution) -> usize {
    exec.initialize().expect("initialize");
    for _ in 0..10 {
        exec.step().expect("step");
    }
    allocations_in(|| {
        for _ in 0..1000 {
            exec.step().expect("step");
        }
    })
}

#[test]
fn the_counter_sees_an_allocation() {
    // The instrument itself works: an assertion of zero below can fail.
    let n = allocations_in(|| drop(std::hint::black_box(vec![1u8; 16])));
    assert_eq!(n, 1);
}

#[test]
fn stepping_mock_components_allocates_nothing() {
    for algorithm in [Algorithm::GaussSeidel, Algorithm::Jacobi] {
        let (_dir, path) = write_temp_ssd(&chain_ssd(10));
        let sys = system::load(&path, &mut MockLoader::standard()).expect("chain system");
        let mut exec = Execution::new(sys, config(algorithm), None, Vec::new()).unwrap();
        let n = allocations_per_1000_steps(&mut exec);
        assert_eq!(n, 0, "{algorithm}: {n} allocations in 1000 macro steps");
    }
}

/// Two TypesAll instances, the first's outputs feeding the second's inputs: Real, Integer
/// of several declared types (one mixed list per direction in FMI 3.0) and Boolean.
fn types_all_pair(version: &str, connectors: &[(&str, &str)]) -> String {
    let fmu = fmu_path(test_fmus(), version, "TypesAll");
    let mut s = format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" version="1.0" name="pair">
<ssd:System name="pair"><ssd:Elements>
<ssd:Component name="a" source="{0}"/>
<ssd:Component name="b" source="{0}"/>
</ssd:Elements><ssd:Connections>
"#,
        fmu.display()
    );
    for (from, to) in connectors {
        s.push_str(&format!(
            "<ssd:Connection startElement=\"a\" startConnector=\"{from}\" endElement=\"b\" endConnector=\"{to}\"/>\n"
        ));
    }
    s.push_str("</ssd:Connections></ssd:System></ssd:SystemStructureDescription>\n");
    s
}

#[test]
fn stepping_imported_fmi3_fmus_allocates_nothing() {
    let ssd = types_all_pair(
        FMI3,
        &[
            ("f32_out", "f32_in"),
            ("f64_out", "f64_in"),
            ("i8_out", "i8_in"),
            ("i32_out", "i32_in"),
            ("u16_out", "u16_in"),
            ("e_out", "e_in"),
            ("b_out", "b_in"),
        ],
    );
    let (_dir, path) = write_temp_ssd(&ssd);
    for algorithm in [Algorithm::GaussSeidel, Algorithm::Jacobi] {
        let sys = system::load(&path, &mut FmuLoader).expect("TypesAll pair");
        let mut exec = Execution::new(sys, config(algorithm), None, Vec::new()).unwrap();
        let n = allocations_per_1000_steps(&mut exec);
        assert_eq!(
            n, 0,
            "FMI 3.0, {algorithm}: {n} allocations in 1000 macro steps"
        );
    }
}

#[test]
fn stepping_imported_fmi2_fmus_allocates_nothing() {
    let ssd = types_all_pair(
        FMI2,
        &[("r_out", "r_in"), ("i_out", "i_in"), ("b_out", "b_in")],
    );
    let (_dir, path) = write_temp_ssd(&ssd);
    let sys = system::load(&path, &mut FmuLoader).expect("TypesAll pair");
    let mut exec = Execution::new(sys, config(Algorithm::GaussSeidel), None, Vec::new()).unwrap();
    let n = allocations_per_1000_steps(&mut exec);
    assert_eq!(n, 0, "FMI 2.0: {n} allocations in 1000 macro steps");
}
