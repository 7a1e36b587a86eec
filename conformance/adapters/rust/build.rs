//! The versions of nalgebra, glam and cgmath for the `about` answer, read from the exact pins
//! (`= "=x.y.z"`) of Cargo.toml, so that they cannot drift from what is linked.

fn main() {
    println!("cargo:rerun-if-changed=Cargo.toml");
    let toml = std::fs::read_to_string("Cargo.toml").expect("Cargo.toml");
    for lib in ["nalgebra", "glam", "cgmath"] {
        let pin = toml
            .lines()
            .find_map(|l| l.strip_prefix(&format!("{lib} = \"=")))
            .and_then(|rest| rest.split('"').next())
            .unwrap_or_else(|| panic!("Cargo.toml must pin {lib} exactly (\"=x.y.z\")"));
        println!("cargo:rustc-env=VERSION_{}={pin}", lib.to_uppercase());
    }
}
