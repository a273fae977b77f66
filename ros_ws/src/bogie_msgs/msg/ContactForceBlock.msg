# A block of wheel-rail contact forces sampled at a fixed rate: the fields of ForceBlock
# (see there), with the samples as float32 in whole newtons.
#
# The contact forces are not on the damage path (the frame stresses come from the suspension
# forces of ForceBlock, float64, bit-exact for replay); they are published for wheel-rail
# load monitoring (P1/P2 impacts, contact loss) and recorded in full. Whole newtons in
# float32 are exact up to 2^24 N = 16.8 MN (above the 10 MN plausibility bound), and 1 N is
# 1.6e-5 of the static wheel load and 1e-4 of the model's own time-step error of P1 (7.7 kN
# at 60 km/h between dt 1e-4 and 5e-5 s). The full sample rate is kept: an 80 km/h P1 peak
# is 0.4 ms wide, and every second sample alone reads it 11 % low. On disk (zstd) a third
# of float64: README, "What is recorded, and what it costs".
#
# header.stamp    time of the FIRST sample of the block
# header.frame_id which bogie's run: "leading_bogie" or "trailing_bogie"
std_msgs/Header header

# Identity of the stream: as ForceBlock (the contact block of a step carries the identity
# of the suspension force block of the same step).
string source_name
string run_id
uint64 sequence

# Time between two samples [s].
float64 sample_period_s

# Number of samples (rows); data_n has n_samples * len(channel_names) values.
uint32 n_samples

# Channel (column) names: contact_w1 .. contact_w4 (wheelsets from the front, left rail).
string[] channel_names

# Contact forces [N], row-major (n_samples x n_channels), rounded to whole newtons;
# positive = compression, 0 = contact lost.
float32[] data_n

# Vehicle speed [m/s] and distance travelled at the first sample [m].
float64 speed_m_s
float64 distance_m
