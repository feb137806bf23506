//! The XYZ/CSV/TXT/PTS column reader on arbitrary bytes (the first byte picks the extension,
//! which decides what six columns mean).
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let Some((&pick, rest)) = data.split_first() else {
        return;
    };
    let name = match pick % 4 {
        0 => "fuzz.xyz",
        1 => "fuzz.csv",
        2 => "fuzz.pts",
        _ => "fuzz.xyzrgb",
    };
    cellscan_fuzz::read_and_check(name, rest);
});
