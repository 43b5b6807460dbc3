use nalgebra::Vector3;
use pdnav_core::trajectory::yaw;
use pdnav_data::simulator::*;

#[test]
fn scratch_tilt() {
    let m = plan(&SimulationConfig { minutes: 14.0, seed: 3, people: 7, sequence_minutes: 2.0 }).unwrap();
    for e in &m.sequences {
        let mut spec = e.spec.clone();
        let mode = std::env::var("SCR_MODE").unwrap_or_default();
        for s in [&mut spec.imu.gyro, &mut spec.imu.accel] {
            if mode == "ideal" || mode == "noise" { s.constant_bias = [0.0; 3]; s.bias_instability = 0.0; s.bias_random_walk = 0.0; s.scale_error = [0.0;3]; s.misalignment = [[0.0;3];3]; }
            if mode == "ideal" { s.noise_density = 0.0; }
        }
        let seq = simulate_sequence(&spec).unwrap();
        let align = (seq.rv[0] * seq.orientation[0].inverse()).inverse();
        let (mut worst, mut sum, mut fx, mut fy) = (0.0f64, 0.0, 0.0, 0.0);
        let mut last_yaw = 0.0;
        for (k, (rv, truth)) in seq.rv.iter().zip(&seq.orientation).enumerate() {
            let err = align * rv * truth.inverse();
            let t = (err * Vector3::z()).z.clamp(-1.0, 1.0).acos().to_degrees();
            worst = worst.max(t); sum += t; last_yaw = yaw(&err).to_degrees();
            let f = align * rv * seq.acce[k];
            fx += f.x; fy += f.y;
        }
        let n = seq.len() as f64;
        eprintln!("SCR {:24} max {:.2} mean {:.2} yaw_end {:.2} fxy {:.3} {:.3}", e.spec.name, worst, sum / n, last_yaw, fx / n, fy / n);
    }
}
