//! Raw-pointer arguments of the C API turned into Rust values, each conversion in one place
//! with its contract. Callers wrap every call in its own `unsafe` block and say why the
//! host's pointer satisfies the contract (the FMI function's documented arguments).

use std::ffi::{CStr, c_char};

/// The `n` elements at `ptr`; `None` when `ptr` is NULL but `n > 0`.
///
/// # Safety
/// When not NULL, `ptr` must point at `n` initialised elements that stay valid and
/// unaliased by writes for `'a`.
pub(crate) unsafe fn slice<'a, T>(ptr: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if ptr.is_null() {
        None
    } else {
        // SAFETY: caller contract: `ptr` holds `n` elements.
        Some(unsafe { std::slice::from_raw_parts(ptr, n) })
    }
}

/// The `n` writable elements at `ptr`; `None` when `ptr` is NULL but `n > 0`.
///
/// # Safety
/// When not NULL, `ptr` must point at `n` elements writable and unaliased for `'a`.
pub(crate) unsafe fn slice_mut<'a, T>(ptr: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if ptr.is_null() {
        None
    } else {
        // SAFETY: caller contract: `ptr` holds `n` writable elements.
        Some(unsafe { std::slice::from_raw_parts_mut(ptr, n) })
    }
}

/// A NUL-terminated UTF-8 string; `None` when NULL or not UTF-8.
///
/// # Safety
/// `s` must be NULL or a NUL-terminated string valid for `'a`.
pub(crate) unsafe fn str_arg<'a>(s: *const c_char) -> Option<&'a str> {
    if s.is_null() {
        return None;
    }
    // SAFETY: caller contract: NUL-terminated and valid for 'a.
    unsafe { CStr::from_ptr(s) }.to_str().ok()
}

/// The one writable value at `ptr`; `None` when NULL.
///
/// # Safety
/// When not NULL, `ptr` must be valid for writes and unaliased for `'a`.
pub(crate) unsafe fn out<'a, T>(ptr: *mut T) -> Option<&'a mut T> {
    // SAFETY: caller contract.
    unsafe { ptr.as_mut() }
}
