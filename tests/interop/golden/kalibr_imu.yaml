#Accelerometers
accelerometer_noise_density: 1.0e-03   #continuous-time noise density [m/s^2/sqrt(Hz)]
accelerometer_random_walk: 2.0e-04     #bias random walk [m/s^3/sqrt(Hz)]

#Gyroscopes
gyroscope_noise_density: 1.0e-04       #continuous-time noise density [rad/s/sqrt(Hz)]
gyroscope_random_walk: 2.0e-05         #bias random walk [rad/s^2/sqrt(Hz)]

rostopic: /imu0                        #the IMU ROS topic
update_rate: 100.0                     #Hz
