# What a robot measures of another robot within comm range: nothing global (Remark 3.1).
uint32 id
float64 range        # metres
float64 bearing      # radians, in the measuring robot's own frame
bool bearing_valid   # false when the two robots stand on the same point
