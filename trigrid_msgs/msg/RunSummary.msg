# The run's outcome, published once at the end; summary_json holds the summary.json text.
std_msgs/Header header
bool complete
string summary_json
