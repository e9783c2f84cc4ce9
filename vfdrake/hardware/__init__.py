"""The station's hardware twin: the robot's LCM interface, the ATI Net F/T receiver (RDT over
UDP), an LCM ``lcmt_force_torque`` receiver, the simulated RDT server and tcpq relay the
rehearsal and the tests use on 127.0.0.1, and the real-time monitor."""
