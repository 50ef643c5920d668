# Run parameters for `scripts/trigrid run --params-file config/run.yaml`; options given on the
# command line override them. 0 for side or a range means: take it from the map.
map: paper_like
robots: 3
seed: 0
policy: paper
side: 0.0
sensing_range: 0.0
comm_range: 0.0
frames: private
max_steps: 20000
consensus_tolerance: 1.0e-06
agree_steps: 3
isolation_steps: 10
message_loss: 0.0
comm_delay: 0
