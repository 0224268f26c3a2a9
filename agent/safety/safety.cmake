# Safety: collision avoidance from the raw laser scan and the range sensors, and the failsafes.
