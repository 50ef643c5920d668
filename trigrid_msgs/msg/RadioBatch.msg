# All radio messages of one step on one robot's outbox or inbox.
uint32 step
uint32 robot_id
RadioMessage[] messages
