//! With the `cuda` feature, force-links libtorch_cuda: the linker's --as-needed would drop it
//! (no symbol is referenced directly) and `tch::Cuda::is_available()` would then be false.
fn main() {
    println!("cargo:rerun-if-env-changed=CARGO_FEATURE_CUDA");
    if std::env::var_os("CARGO_FEATURE_CUDA").is_some() {
        println!("cargo:rustc-link-arg-bins=-Wl,--no-as-needed,-ltorch_cuda,--as-needed");
    }
}
