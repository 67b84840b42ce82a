# The payload on a link, estimated from the joint torques at rest (thesis 5.1.1, parameter
# estimator), with its confidence. A component of the centre of mass that the poses seen do
# not determine (at one pose: the one along gravity) is NaN with std inf and observable false.
std_msgs/Header header              # stamp: the newest sample in the window; frame_id: the link
string link                         # the link that carries the payload; com is in its frame
float64 mass                        # kg
float64 mass_std                    # kg, one standard deviation
float64[3] com                      # m, centre of mass in the link's frame
float64[3] com_std                  # m, one standard deviation per component
bool[3] com_observable
uint32 samples                      # samples at rest used
uint32 poses                        # distinct rest poses among them
float64 residual_rms                # N m, rms of the joint torques the estimate leaves unexplained
uint32 samples_dropped              # samples rejected (NaN, missing efforts, other joints) since the last estimate
