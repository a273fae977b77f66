# Accumulated Palmgren-Miner fatigue damage at the hotspots of the bogie frame.
#
# header.stamp    time of the last stress sample included
# header.frame_id which bogie
std_msgs/Header header

# Hotspot identity, one entry per hotspot (same order in every array below): FE element
# id, and the stress points and labels joined by newline characters in element_ids order, as
# in StressBlock (bogie_common.hotspot_names; recordings before issue 17 have string[]
# points and string[] labels instead).
uint32[] element_ids
string points_joined
string labels_joined

# Damage from closed rainflow cycles only [-].
float64[] damage_closed
# Damage including the open residue counted as half cycles [-].
float64[] damage_with_residue
# Closed cycles counted (full cycles; half cycles count 0.5).
float64[] cycles_counted
# Largest stress range counted so far [Pa].
float64[] max_range_pa
# Damage rate per km travelled [1/km] and per hour of operation [1/h].
float64[] damage_rate_per_km
float64[] damage_rate_per_hour
# Remaining life to D_crit at the current rate [km] and [h] (inf when the rate is 0).
float64[] remaining_life_km
float64[] remaining_life_hours

# Model used: S-N curve and mean-stress correction (human-readable descriptions).
string sn_curve
string mean_stress_model
# Critical Miner sum D_crit [-].
float64 critical_damage
# Index (into the arrays above) of the hotspot with the largest damage_with_residue.
uint32 critical_index

# Stress time processed [s] and distance travelled [m] since the damage state began.
float64 elapsed_s
float64 distance_m

# Input accounting: force stream identity (source, run, sequence) of the last accepted
# block, blocks accepted, blocks rejected (bad data, implausible values, repeats,
# implausible sequence jumps), sequence gaps detected and the blocks missing in them.
string last_source_name
string last_run_id
uint64 last_sequence
uint64 blocks_accepted
uint64 blocks_rejected
uint64 sequence_gaps
uint64 blocks_missing
