# Values of vertices a receiver may lack, at labels (a[i], b[i]) of the grid its RadioMessage
# carries, like MapFragment: a patrol's last visit steps, visited vertices' blocked-edge masks,
# or found targets (value 1). Each only grows, so merging is a per-vertex maximum.
int32[] a
int32[] b
uint32[] value
