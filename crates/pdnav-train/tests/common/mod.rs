//! Helpers of the training test binaries (each binary owns burn's global RNG, so they cannot
//! share one binary).

use std::path::Path;

use pdnav_train::trainer::TrainOptions;

pub fn options(resume: bool, stop_after: Option<usize>) -> TrainOptions {
    TrainOptions {
        resume,
        progress: false,
        stop_after,
        cancel: None,
    }
}

/// The tensors of a safetensors file by name (independent of the header's key order).
pub fn tensors(path: &Path) -> Vec<(String, Vec<u8>)> {
    let bytes = std::fs::read(path).unwrap();
    let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
    let header: serde_json::Value = serde_json::from_slice(&bytes[8..8 + n]).unwrap();
    let data = &bytes[8 + n..];
    let mut out: Vec<(String, Vec<u8>)> = header
        .as_object()
        .unwrap()
        .iter()
        .filter(|(k, _)| *k != "__metadata__")
        .map(|(k, v)| {
            let o = v["data_offsets"].as_array().unwrap();
            let (a, b) = (
                o[0].as_u64().unwrap() as usize,
                o[1].as_u64().unwrap() as usize,
            );
            (k.clone(), data[a..b].to_vec())
        })
        .collect();
    out.sort();
    out
}
