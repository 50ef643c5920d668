# All radio messages one robot sent at one step: its outbox (what a robot receives rides in
# its Observation).
uint32 step
uint32 robot_id
RadioMessage[] messages
