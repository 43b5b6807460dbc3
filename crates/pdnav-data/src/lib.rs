//! pdnav-data: every source of IMU recordings, brought into one [`recording::Recording`] type in a
//! gravity-aligned world frame at 100 Hz, plus the pedestrian simulator, windows and prompts.
