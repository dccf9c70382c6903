//! The child side of out-of-process hosting: `exocosim fmu-host` loads one FMU instance
//! and serves the [`super::protocol`] on its stdin/stdout until stdin closes.
//!
//! The host ignores SIGINT (a Ctrl-C reaches every process of the terminal's group; the
//! master handles it and ends the host by closing the pipe) and exits when stdin closes,
//! so it never outlives the master. The FMU's own writes to stdout would corrupt the protocol, so the pipe to the master is
//! moved to a private descriptor first and descriptor 1 is pointed at stderr: whatever the
//! FMU prints ends up in the master's stderr.

use std::io::{BufReader, BufWriter};
use std::process::ExitCode;
use std::sync::Arc;

use super::protocol::{Op, Reader, Writer, read_frame};
use crate::import::Fmu;
use crate::instance::{CoSimInstance, SavedState, StepOutcome};

/// Entry point of the hidden `exocosim fmu-host` subcommand. Returns when the master closes
/// the pipe (exit 0) or the protocol breaks (exit 2, message on stderr).
pub fn serve_stdio() -> ExitCode {
    match serve() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("exocosim fmu-host: {e}");
            ExitCode::from(2)
        }
    }
}

#[cfg(unix)]
fn protocol_output() -> std::io::Result<std::fs::File> {
    use std::os::fd::FromRawFd;
    // SAFETY: duplicates descriptor 1, which this process owns; no memory is involved.
    let fd = unsafe { libc::dup(1) };
    if fd < 0 {
        return Err(std::io::Error::last_os_error());
    }
    // SAFETY: points descriptor 1 at stderr (descriptor 2); the pipe lives on in `fd`.
    if unsafe { libc::dup2(2, 1) } < 0 {
        return Err(std::io::Error::last_os_error());
    }
    // SAFETY: `fd` is a fresh descriptor owned by nothing else; the File takes it over.
    Ok(unsafe { std::fs::File::from_raw_fd(fd) })
}

fn serve() -> Result<(), String> {
    // Ctrl-C in a terminal signals the whole process group: the master finishes its step
    // and closes its files, and this host must stay alive to answer until it is told to
    // end (its stdin closes). SIGTERM is left alone: sent to the host alone, it ends it.
    #[cfg(unix)]
    // SAFETY: installs the "ignore" disposition; no handler code runs.
    unsafe {
        libc::signal(libc::SIGINT, libc::SIG_IGN);
    }
    #[cfg(unix)]
    let output = protocol_output().map_err(|e| format!("cannot set up the pipe: {e}"))?;
    #[cfg(not(unix))]
    let output = std::io::stdout();
    let mut out = BufWriter::new(output);
    let mut input = BufReader::new(std::io::stdin().lock());
    let mut frame = Vec::new();
    let mut w = Writer::default();
    let mut inst: Option<Box<dyn CoSimInstance>> = None;
    let mut fmu: Option<Arc<Fmu>> = None;
    loop {
        match read_frame(&mut input, &mut frame) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => break,
            Err(e) => return Err(format!("reading a request: {e}")),
        }
        let mut r = Reader::new(&frame);
        let op = r.u8().map_err(|e| e.to_string())?;
        let op = Op::from_u8(op).ok_or_else(|| format!("unknown request {op}"))?;
        w.start(0);
        let result = handle(op, &mut r, &mut w, &mut inst, &mut fmu);
        if let Err(message) = result {
            w.start(1);
            w.buf.extend_from_slice(message.as_bytes());
        }
        w.send(&mut out)
            .map_err(|e| format!("writing a reply: {e}"))?;
    }
    drop(inst); // fmiXFreeInstance before the library goes
    drop(fmu);
    Ok(())
}

fn handle(
    op: Op,
    r: &mut Reader,
    w: &mut Writer,
    inst: &mut Option<Box<dyn CoSimInstance>>,
    fmu: &mut Option<Arc<Fmu>>,
) -> Result<(), String> {
    let io = |e: std::io::Error| format!("malformed request: {e}");
    if op == Op::Instantiate {
        let root = r.str().map_err(io)?;
        let name = r.str().map_err(io)?;
        let logging = r.u8().map_err(io)? != 0;
        let loaded = Arc::new(Fmu::load(std::path::Path::new(&root)).map_err(|e| e.to_string())?);
        *inst = Some(
            loaded
                .instantiate(&name, logging)
                .map_err(|e| e.to_string())?,
        );
        *fmu = Some(loaded);
        return Ok(());
    }
    let i = inst
        .as_mut()
        .ok_or_else(|| "no instance: Instantiate first".to_string())?;
    let fe = |e: crate::instance::FmuError| e.to_string();
    match op {
        Op::Instantiate => unreachable!("handled above"),
        Op::SetReal => {
            let vrs = r.u32s().map_err(io)?;
            let vals = r.f64s().map_err(io)?;
            i.set_real(&vrs, &vals).map_err(fe)?;
        }
        Op::GetReal => {
            let vrs = r.u32s().map_err(io)?;
            let mut vals = vec![0.0; vrs.len()];
            i.get_real(&vrs, &mut vals).map_err(fe)?;
            w.f64s(&vals);
        }
        Op::SetInteger => {
            let vrs = r.u32s().map_err(io)?;
            let vals = r.i64s().map_err(io)?;
            i.set_integer(&vrs, &vals).map_err(fe)?;
        }
        Op::GetInteger => {
            let vrs = r.u32s().map_err(io)?;
            let mut vals = vec![0; vrs.len()];
            i.get_integer(&vrs, &mut vals).map_err(fe)?;
            w.i64s(&vals);
        }
        Op::SetBoolean => {
            let vrs = r.u32s().map_err(io)?;
            let vals = r.bools().map_err(io)?;
            i.set_boolean(&vrs, &vals).map_err(fe)?;
        }
        Op::GetBoolean => {
            let vrs = r.u32s().map_err(io)?;
            let mut vals = vec![false; vrs.len()];
            i.get_boolean(&vrs, &mut vals).map_err(fe)?;
            w.bools(&vals);
        }
        Op::SetString => {
            let vrs = r.u32s().map_err(io)?;
            let vals = r.strs().map_err(io)?;
            i.set_string(&vrs, &vals).map_err(fe)?;
        }
        Op::GetString => {
            let vrs = r.u32s().map_err(io)?;
            let mut vals = vec![String::new(); vrs.len()];
            i.get_string(&vrs, &mut vals).map_err(fe)?;
            w.strs(&vals);
        }
        Op::EnterInitializationMode => {
            let start = r.f64().map_err(io)?;
            let stop = (r.u8().map_err(io)? != 0, r.f64().map_err(io)?);
            let tol = (r.u8().map_err(io)? != 0, r.f64().map_err(io)?);
            i.enter_initialization_mode(start, stop.0.then_some(stop.1), tol.0.then_some(tol.1))
                .map_err(fe)?;
        }
        Op::ExitInitializationMode => i.exit_initialization_mode().map_err(fe)?,
        Op::DoStep => {
            let t = r.f64().map_err(io)?;
            let h = r.f64().map_err(io)?;
            let outcome = i.do_step(t, h).map_err(fe)?;
            w.u8(match outcome {
                StepOutcome::Completed => 0,
                StepOutcome::Discarded => 1,
                StepOutcome::Terminate => 2,
            });
        }
        Op::Terminate => i.terminate().map_err(fe)?,
        Op::Reset => i.reset().map_err(fe)?,
        Op::SaveState => {
            let s = i.save_state().map_err(fe)?;
            w.u64(s.0 as u64);
        }
        Op::RestoreState => {
            let s = SavedState(r.u64().map_err(io)? as usize);
            i.restore_state(s).map_err(fe)?;
        }
        Op::FreeState => {
            let s = SavedState(r.u64().map_err(io)? as usize);
            i.free_state(s).map_err(fe)?;
        }
        Op::SerializeState => {
            let s = SavedState(r.u64().map_err(io)? as usize);
            let bytes = i.serialize_state(s).map_err(fe)?;
            w.bytes(&bytes);
        }
        Op::DeserializeState => {
            let bytes = r.bytes().map_err(io)?;
            let s = i.deserialize_state(&bytes).map_err(fe)?;
            w.u64(s.0 as u64);
        }
    }
    Ok(())
}
