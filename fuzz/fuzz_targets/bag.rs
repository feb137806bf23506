//! cellscan-bag's ROS bag 2.0 reader and RealSense recording index on arbitrary bytes: open (index or
//! chunk scan), every message of every chunk (bz2 and lz4 decompression), the streams' first frames
//! decoded to depth and color images.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let Some(path) = cellscan_fuzz::scratch_file("fuzz.bag", data) else {
        return;
    };
    if let Ok(mut bag) = cellscan_bag::Bag::open(&path) {
        let chunks = bag.chunks().len();
        let _ = bag.for_each_message(&|_| true, &mut |m| {
            assert!(
                m.chunk < chunks,
                "a message of chunk {} of {chunks}",
                m.chunk
            );
            Ok(())
        });
        assert!(
            bag.bytes_decompressed <= 1 << 30,
            "decompressed {} bytes from a {}-byte input",
            bag.bytes_decompressed,
            data.len()
        );
    }
    if let Ok(mut rec) = cellscan_bag::Recording::open(&path) {
        for s in 0..rec.streams.len() {
            let depth = rec.streams[s].is_depth();
            for f in 0..rec.streams[s].frames.len().min(3) {
                let Ok(frame) = rec.read_frame(s, f) else {
                    continue;
                };
                if depth {
                    if let Ok(img) = cellscan_bag::depth_image(&frame) {
                        assert_eq!(img.data.len(), img.width as usize * img.height as usize);
                    }
                } else if let Ok(img) = cellscan_bag::color_image(&frame) {
                    assert_eq!(img.rgb.len(), img.width as usize * img.height as usize);
                }
            }
        }
    }
});
