//! Writing simulated sequences in RIDI's layout, so that the RIDI loader reads them like real data:
//! `<root>/datasets/data_publish_v2/<seq>/processed/data.csv` and `<root>/{train,val,test}_list.txt`.
//!
//! `data.csv` is what pandas' `to_csv` writes in RIDI's `gen_dataset.py`: an unnamed index column,
//! `time` in ns, then the sensor columns and the pose, quaternions w, x, y, z. Phone sensor values
//! (gyro, acce, linacce, grav, magnet, rv) are written at the phone's own single precision (Android
//! delivers them as 32-bit floats) and the pose at double precision, each as the shortest decimal
//! that reads back to the same number (ryu), which keeps the files small and the writing fast.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use nalgebra::{UnitQuaternion, Vector3};
use pdnav_core::io::atomic::write_file;

use super::sequence::SimulatedSequence;
use crate::loaders::lists::{list_file, Split, TRAIN_VAL_TEST_LISTS};
use crate::Result;

/// Where RIDI keeps its sequence folders, under the data set root.
pub const RIDI_SEQUENCES_DIR: &str = "datasets/data_publish_v2";
/// The header of RIDI's `processed/data.csv`.
pub const RIDI_HEADER: &str = ",time,gyro_x,gyro_y,gyro_z,acce_x,acce_y,acce_z,linacce_x,linacce_y,\
linacce_z,grav_x,grav_y,grav_z,magnet_x,magnet_y,magnet_z,pos_x,pos_y,pos_z,ori_w,ori_x,ori_y,ori_z,\
rv_w,rv_x,rv_y,rv_z";

/// The folder of sequence `name` under the data set `root`.
pub fn sequence_dir(root: &Path, name: &str) -> PathBuf {
    root.join(RIDI_SEQUENCES_DIR).join(name)
}

/// The `processed/data.csv` of sequence `name` under the data set `root`.
pub fn sequence_csv(root: &Path, name: &str) -> PathBuf {
    sequence_dir(root, name).join("processed").join("data.csv")
}

/// RIDI's split list file for `split` (train, val or test).
pub fn split_list_path(root: &Path, split: Split) -> Result<PathBuf> {
    Ok(root.join(list_file("RIDI", split, &TRAIN_VAL_TEST_LISTS)?))
}

/// Writes `seq` as a RIDI `data.csv` at `path` (parent folders created), atomically; returns
/// the byte count.
pub fn write_ridi_csv(path: &Path, seq: &SimulatedSequence) -> Result<u64> {
    let bytes = ridi_csv(seq);
    write_file(path, &bytes)?;
    Ok(bytes.len() as u64)
}

/// The text of a RIDI `data.csv` for `seq`.
fn ridi_csv(seq: &SimulatedSequence) -> Vec<u8> {
    let mut row = Row {
        line: Vec::with_capacity(512),
        ryu: ryu::Buffer::new(),
    };
    let mut out = Vec::with_capacity((seq.len() + 1) * 400);
    out.extend_from_slice(RIDI_HEADER.as_bytes());
    out.push(b'\n');
    for i in 0..seq.len() {
        row.line.clear();
        row.int(i as i64);
        row.int(seq.time_ns[i]);
        for v in [
            &seq.gyro[i],
            &seq.acce[i],
            &seq.linacce[i],
            &seq.grav[i],
            &seq.magnet[i],
        ] {
            row.single3(v);
        }
        row.double3(&seq.position[i]);
        row.quat(&seq.orientation[i], false);
        row.quat(&seq.rv[i], true);
        // Every field ends in a comma; the last one becomes the line end.
        if let Some(last) = row.line.last_mut() {
            *last = b'\n';
        }
        out.extend_from_slice(&row.line);
    }
    out
}

/// Writes a split list: one sequence name a line. An identical list is left alone and a new one
/// replaces the old atomically, so that processes reading the data set while another prepares
/// it (the demo's side-by-side trainings) never see a half-written list.
pub fn write_split_list(path: &Path, names: &[&str]) -> Result<()> {
    let mut text = String::new();
    for n in names {
        text.push_str(n);
        text.push('\n');
    }
    if fs::read_to_string(path).is_ok_and(|old| old == text) {
        return Ok(());
    }
    Ok(write_file(path, text.as_bytes())?)
}

/// One CSV line being formatted.
struct Row {
    line: Vec<u8>,
    ryu: ryu::Buffer,
}

impl Row {
    fn int(&mut self, v: i64) {
        // Writing to a Vec cannot fail.
        let _ = write!(self.line, "{v},");
    }

    fn single(&mut self, v: f64) {
        self.line
            .extend_from_slice(self.ryu.format(v as f32).as_bytes());
        self.line.push(b',');
    }

    fn double(&mut self, v: f64) {
        self.line.extend_from_slice(self.ryu.format(v).as_bytes());
        self.line.push(b',');
    }

    fn single3(&mut self, v: &Vector3<f64>) {
        v.iter().for_each(|&x| self.single(x));
    }

    fn double3(&mut self, v: &Vector3<f64>) {
        v.iter().for_each(|&x| self.double(x));
    }

    /// w, x, y, z.
    fn quat(&mut self, q: &UnitQuaternion<f64>, single: bool) {
        for x in [q.w, q.i, q.j, q.k] {
            if single {
                self.single(x)
            } else {
                self.double(x)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn split_lists_are_replaced_whole_and_leave_no_temporary_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("train_list.txt");
        write_split_list(&path, &["a", "b"]).unwrap();
        write_split_list(&path, &["a", "b"]).unwrap();
        assert_eq!(fs::read_to_string(&path).unwrap(), "a\nb\n");
        write_split_list(&path, &["c"]).unwrap();
        assert_eq!(fs::read_to_string(&path).unwrap(), "c\n");
        let names: Vec<_> = fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, ["train_list.txt"]);
    }
}
