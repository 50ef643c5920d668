# What a run is: published once at start (latched) and recorded first.
std_msgs/Header header
string map_name
string map_yaml               # the map file text, exactly as loaded
geometry_msgs/Polygon boundary
geometry_msgs/Polygon[] obstacles
float64 side
float64 sensing_range
float64 comm_range
uint32 robots
uint32 seed
string policy
string frames
string config_json            # every run parameter, as JSON
