//! The progress bar of `exocosim run` on a terminal, fed by the execution's progress
//! callback. It appears only for runs longer than two seconds and is cleared when the
//! returned [`Bar`] is dropped (after the run, whatever its outcome).

use std::cell::RefCell;
use std::rc::Rc;
use std::time::{Duration, Instant};

use exocosim::execution::{Progress, ProgressFn};
use indicatif::{ProgressBar, ProgressStyle};

/// Owns the bar; dropping it clears the bar from the terminal.
pub struct Bar(Rc<RefCell<Option<ProgressBar>>>);

impl Drop for Bar {
    fn drop(&mut self) {
        if let Some(b) = self.0.borrow_mut().take() {
            b.finish_and_clear();
        }
    }
}

/// A progress callback drawing a bar on stderr, and the bar's owner.
pub fn bar() -> (ProgressFn, Bar) {
    let started = Instant::now();
    let shared = Rc::new(RefCell::new(None::<ProgressBar>));
    let bar = Rc::clone(&shared);
    let callback = Box::new(move |p: &Progress| {
        let mut bar = bar.borrow_mut();
        if bar.is_none() {
            if started.elapsed() < Duration::from_secs(2) {
                return;
            }
            let b = ProgressBar::new(p.total_steps)
                .with_elapsed(started.elapsed())
                .with_position(p.steps);
            if let Ok(style) = ProgressStyle::with_template(
                "{elapsed_precise} [{bar:40}] {percent:>3}% t = {msg} s, ETA {eta}",
            ) {
                b.set_style(style.progress_chars("=> "));
            }
            *bar = Some(b);
        }
        if let Some(b) = bar.as_ref() {
            b.set_position(p.steps);
            b.set_message(format!("{:.3}", p.time));
        }
    });
    (callback, Bar(shared))
}
