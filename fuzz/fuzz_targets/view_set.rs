//! cellscan-recon's view-set file (JSON, and TOML when the first byte is odd) on arbitrary text.
#![no_main]

use std::path::Path;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let Some((&pick, rest)) = data.split_first() else {
        return;
    };
    let Some(text) = cellscan_fuzz::text(rest) else {
        return;
    };
    let toml = pick % 2 == 1;
    let file = Path::new(if toml {
        "/nonexistent/fuzz/views.toml"
    } else {
        "/nonexistent/fuzz/views.json"
    });
    let _ = cellscan_recon::ViewSet::parse(text, toml, file);
});
