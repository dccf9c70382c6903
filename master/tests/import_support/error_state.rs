//! What the FMI 2 and FMI 3 import tests check the same way: log capture, and the
//! importer's refusal to call Terminate on an instance in its Error state.

use std::sync::{Arc, Mutex};

use exocosim::import::Fmu;

/// A `tracing` writer collecting everything into a shared buffer.
#[derive(Clone, Default)]
pub struct Captured(pub Arc<Mutex<Vec<u8>>>);

impl std::io::Write for Captured {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.lock().unwrap().extend_from_slice(buf);
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// After `<fmi>ExitInitializationMode` returns Error the FMU is in its Error state, where
/// the standard allows no `<fmi>Terminate`: neither an explicit `terminate` nor dropping
/// the instance may call it (the `CounterFailsInit` test FMU logs an error if it is called
/// there). A Reset leaves the Error state, after which Terminate is called again. `fmi` is
/// the function prefix, `fmi2` or `fmi3`.
pub fn no_terminate_in_the_error_state(fmu: &Arc<Fmu>, fmi: &str) {
    let captured = Captured::default();
    let writer = captured.clone();
    let subscriber = tracing_subscriber::fmt()
        .with_writer(move || writer.clone())
        .with_ansi(false)
        .with_max_level(tracing::Level::TRACE)
        .finish();
    tracing::subscriber::with_default(subscriber, || {
        let mut inst = fmu.instantiate("failing", false).unwrap();
        inst.enter_initialization_mode(0.0, Some(1.0), None)
            .unwrap();
        let err = inst.exit_initialization_mode().unwrap_err().to_string();
        let expected = format!("failing: {fmi}ExitInitializationMode returned {fmi}Error");
        assert!(err.contains(&expected), "{err}");
        let err = inst.terminate().unwrap_err().to_string();
        let expected = format!("{fmi}Terminate: not called, the FMU is in its Error state");
        assert!(err.contains(&expected), "{err}");
        drop(inst);

        let mut inst = fmu.instantiate("recovered", false).unwrap();
        inst.enter_initialization_mode(0.0, Some(1.0), None)
            .unwrap();
        assert!(inst.exit_initialization_mode().is_err());
        inst.reset().unwrap();
        inst.enter_initialization_mode(0.0, Some(1.0), None)
            .unwrap();
        inst.terminate().unwrap();
    });
    let text = String::from_utf8(captured.0.lock().unwrap().clone()).unwrap();
    assert!(
        text.contains(&format!(
            "{fmi}ExitInitializationMode: refused (test build)"
        )),
        "the FMU's own error message did not arrive:\n{text}"
    );
    assert!(
        !text.contains("Terminate called in the Error state"),
        "Terminate was called in the Error state:\n{text}"
    );
}
