//! Compiles the lazy BLAS/LAPACK forwarders (src/lazy_blas.c) into a static library that
//! follows clarabel's objects on the link line (this crate is a dependency of blas-src and
//! lapack-src, which clarabel depends on).

fn main() {
    println!("cargo:rerun-if-changed=src/lazy_blas.c");
    cc::Build::new()
        .file("src/lazy_blas.c")
        .flag_if_supported("-Wall")
        .flag_if_supported("-Wextra")
        .compile("drake_lazy_blas");
    // dlopen and dlsym (in libc since glibc 2.34; libdl for older systems), pthread_once.
    println!("cargo:rustc-link-lib=dylib=dl");
    println!("cargo:rustc-link-lib=dylib=pthread");
}
