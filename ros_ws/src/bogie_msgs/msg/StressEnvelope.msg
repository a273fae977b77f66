# The min/max envelope of the hotspot stresses over consecutive windows of window_samples
# samples: a decimated trace for screens (the dashboard), published by stress_node beside the
# full-rate StressBlock, about envelope_rate_hz windows per second. Not on the damage path.
# Window i of this message holds the stress samples first_sample + i * window_samples ..
# + window_samples - 1 of the stress publisher's stream; windows do not depend on how the
# stream was split into blocks (bogie_stress.stress_envelope). A message goes out for each
# stress block that completes a window (none for a block that completes none).
#
# header.stamp    time of the FIRST sample of the FIRST window
# header.frame_id which bogie (copied from the force blocks)
std_msgs/Header header

# The stress publisher's run (the run_id of its StressBlocks) and this topic's own message
# count (+1 per message from 0): a gap is an envelope message not received.
string run_id
uint64 sequence

# Identity of the force block whose stress completed the last window (copied).
string source_name
string source_run_id
uint64 source_sequence

# Index of the first window's first sample in the stress stream since it (re)started: it
# restarts at 0 after a gap in the force blocks, a new force run, another sample period or
# hotspot set (the signal is not continuous there); the window left incomplete there is
# published alone first, with window_samples = the samples it has.
uint64 first_sample

# Time between two stress samples [s] and samples per window (window i starts at
# header.stamp + i * window_samples * sample_period_s).
float64 sample_period_s
uint32 window_samples
uint32 n_windows

# Hotspot identity, one entry per column, as in StressBlock (bogie_common.hotspot_names).
uint32[] element_ids
string points_joined
string labels_joined

# Scalar stress measure of the columns (as in StressBlock).
string measure

# Per window and hotspot the smallest and the largest stress [Pa], row-major
# (n_windows x n_hotspots), rounded to float32 (rounding is monotonic: the float32 of the
# window's float64 min/max; a trace for the eye, 7 significant digits; not on the damage path).
float32[] min_pa
float32[] max_pa
