//! BLAS and LAPACK for clarabel's SDP cones, loaded on first use (see `Cargo.toml` and
//! `src/lazy_blas.c`): the Fortran symbols come from the C forwarders compiled by the build
//! script; [`load`] opens the system's libraries and says why when it cannot.

#![no_std]

extern crate std;

use std::string::String;

extern "C" {
    fn drake_lazy_blas_load(msg: *mut core::ffi::c_char, len: usize) -> core::ffi::c_int;
}

/// Loads the system's BLAS and LAPACK (once, thread-safe). `Err` names the libraries tried
/// and why each failed, or the routine missing; call it before any SDP so that a missing
/// library is an error rather than an abort inside a BLAS call.
pub fn load() -> Result<(), String> {
    let mut buf = [0u8; 512];
    // SAFETY: the buffer outlives the call, which writes at most `len` bytes, NUL-terminated.
    let rc = unsafe { drake_lazy_blas_load(buf.as_mut_ptr().cast(), buf.len()) };
    if rc == 0 {
        return Ok(());
    }
    let end = buf.iter().position(|&b| b == 0).unwrap_or(buf.len());
    Err(String::from_utf8_lossy(&buf[..end]).into_owned())
}
