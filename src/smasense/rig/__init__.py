"""The simulated rig: wire physics, bias spring, current source, sensors and excitation signals."""
