//! An in-process bus: every member receives what the others send (not its own frames),
//! like a real CAN bus without arbitration. For unit tests and same-process twins.

use super::{CanBus, TransportError};
use crate::frame::Frame;
use std::collections::{HashMap, VecDeque};
use std::sync::{Arc, Condvar, LazyLock, Mutex};
use std::time::{Duration, Instant};

#[derive(Default)]
struct Shared {
    queues: Mutex<Vec<Option<VecDeque<Frame>>>>,
    ready: Condvar,
}

static BUSES: LazyLock<Mutex<HashMap<String, Arc<Shared>>>> = LazyLock::new(Default::default);

/// One member of a named in-process bus.
pub struct MemoryBus {
    name: String,
    shared: Arc<Shared>,
    me: usize,
}

impl MemoryBus {
    /// Join (creating if needed) the bus called `name`.
    pub fn join(name: &str) -> MemoryBus {
        let shared = BUSES
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .entry(name.to_owned())
            .or_default()
            .clone();
        let me = {
            let mut q = shared.queues.lock().unwrap_or_else(|p| p.into_inner());
            q.push(Some(VecDeque::new()));
            q.len() - 1
        };
        MemoryBus {
            name: name.to_owned(),
            shared,
            me,
        }
    }
}

impl Drop for MemoryBus {
    fn drop(&mut self) {
        let mut q = self.shared.queues.lock().unwrap_or_else(|p| p.into_inner());
        q[self.me] = None;
    }
}

impl CanBus for MemoryBus {
    fn send(&mut self, frame: &Frame) -> Result<(), TransportError> {
        let mut q = self.shared.queues.lock().unwrap_or_else(|p| p.into_inner());
        for (i, slot) in q.iter_mut().enumerate() {
            if i != self.me
                && let Some(queue) = slot
            {
                queue.push_back(*frame);
            }
        }
        self.shared.ready.notify_all();
        Ok(())
    }

    fn recv(&mut self, timeout: Duration) -> Result<Option<Frame>, TransportError> {
        let deadline = Instant::now() + timeout;
        let mut q = self.shared.queues.lock().unwrap_or_else(|p| p.into_inner());
        loop {
            if let Some(f) = q[self.me].as_mut().and_then(|qq| qq.pop_front()) {
                return Ok(Some(f));
            }
            let now = Instant::now();
            if now >= deadline {
                return Ok(None);
            }
            q = self
                .shared
                .ready
                .wait_timeout(q, deadline - now)
                .unwrap_or_else(|p| p.into_inner())
                .0;
        }
    }

    fn describe(&self) -> String {
        format!("memory:{}", self.name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn members_see_each_other_not_themselves() {
        let mut a = MemoryBus::join("t-members");
        let mut b = MemoryBus::join("t-members");
        let f = Frame::new(0x123, &[1]).unwrap();
        a.send(&f).unwrap();
        assert_eq!(b.recv(Duration::from_millis(10)).unwrap(), Some(f));
        assert_eq!(a.recv(Duration::ZERO).unwrap(), None);
    }
}
