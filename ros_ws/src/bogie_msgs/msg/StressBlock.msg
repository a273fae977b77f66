# A block of stresses at the hotspots of the bogie frame, one column per hotspot.
#
# header.stamp    time of the FIRST sample of the block (copied from the force block)
# header.frame_id which bogie (copied from the force block)
std_msgs/Header header

# This stress publisher's run (UUID made at its start) and its own block count (+1 per
# block from 0), which tell the stress hop's losses apart.
string run_id
uint64 sequence

# Identity of the force block this stress block was computed from (copied): its source,
# run and sequence. The fatigue node keeps sequence integrity on this identity, so a
# restarted stress node neither loses nor doubles damage.
string source_name
string source_run_id
uint64 source_sequence

# Time between two samples [s].
float64 sample_period_s

# Number of samples (rows) in this block.
uint32 n_samples

# Hotspot identity, one entry per column: FE element id, and the stress point
# ("centroid", "corner:<grid id>", "z1", "z2", ...) and a human-readable label of each
# column, joined by newline characters in element_ids order: one string per field, not one per
# hotspot (bogie_common.hotspot_names; recordings before issue 17 have string[] points and
# string[] labels instead).
uint32[] element_ids
string points_joined
string labels_joined

# Scalar stress measure of the columns: signed_von_mises, max_principal, von_mises
# or thesis_von_mises_sum.
string measure

# Stress [Pa], row-major (n_samples x n_hotspots).
float64[] data_pa

# Vehicle speed [m/s] and distance travelled at the first sample [m].
float64 speed_m_s
float64 distance_m
