# Filtered joint state with its confidence (thesis 3.4): the estimator's output.
std_msgs/Header header
string[] name
float64[] position                  # rad or m
float64[] velocity                  # rad/s or m/s
float64[] acceleration              # rad/s^2 or m/s^2
float64[] position_variance         # rad^2 or m^2
float64[] velocity_variance
float64[] acceleration_variance
uint32 samples_dropped              # raw samples missed or rejected since the last estimate
string estimator                    # the plugin that produced it
