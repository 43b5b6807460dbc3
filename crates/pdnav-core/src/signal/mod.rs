//! Signal processing: the paper's STFT front end, resampling and decimation.
