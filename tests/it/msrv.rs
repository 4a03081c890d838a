//! The minimum Rust version Cargo.toml and the README state is what the locked
//! dependencies need: the highest `rust-version` among them (`cargo metadata --locked`).

fn version(v: &str) -> Vec<u64> {
    v.split('.').map(|p| p.parse().unwrap_or(0)).collect()
}

/// The highest `rust_version` among `packages` (cargo metadata's), with the package
/// that states it.
fn highest(packages: &[serde_json::Value]) -> Option<(Vec<u64>, String)> {
    packages
        .iter()
        .filter_map(|p| {
            let v = p.get("rust_version")?.as_str()?;
            Some((
                version(v),
                format!("{} {}", p["name"].as_str()?, p["version"].as_str()?),
            ))
        })
        .max()
}

fn metadata() -> serde_json::Value {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = std::process::Command::new(cargo)
        .args(["metadata", "--format-version", "1", "--locked", "--offline"])
        .output()
        .expect("cargo metadata runs");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("cargo metadata prints JSON")
}

#[test]
fn the_stated_rust_version_is_the_highest_a_locked_dependency_needs() {
    let m = metadata();
    let packages = m["packages"].as_array().unwrap();
    let ours: Vec<&serde_json::Value> = packages.iter().filter(|p| p["source"].is_null()).collect();
    let deps: Vec<serde_json::Value> = packages.iter().filter(|p| !p["source"].is_null()).cloned().collect();
    let (need, who) = highest(&deps).expect("some dependency states a rust-version");
    let need_text = need.iter().map(u64::to_string).collect::<Vec<_>>().join(".");
    for p in ours {
        let stated = p["rust_version"].as_str().unwrap_or("none");
        assert_eq!(
            version(stated),
            need,
            "{} states rust-version {stated}; {who} needs {need_text}",
            p["name"]
        );
    }
    let readme = std::fs::read_to_string("README.md").unwrap();
    assert!(
        readme.contains(&format!("({need_text} or newer")),
        "README.md does not state Rust {need_text} or newer"
    );
    // The comparison would see a dependency that needs more.
    let mut more = deps.clone();
    more.push(serde_json::json!({"name": "future", "version": "1.0.0", "rust_version": "1.200"}));
    assert_eq!(highest(&more).unwrap().0, vec![1, 200]);
}
