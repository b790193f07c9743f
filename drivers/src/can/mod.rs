//! CAN transport for the master, the slave and the force/torque sensor (being built).
