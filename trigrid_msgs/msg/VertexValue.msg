# A value of one vertex a receiver may lack, at its position in the sender->receiver frame like
# MapEntry: a patrol's last visit step, or a visited vertex's blocked-edge mask. Each only
# grows, so merging is a per-vertex maximum.
float64 x
float64 y
uint32 value
