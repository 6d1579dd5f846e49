"""
Identify a stand's twin from one recorded flight (DESIGN §8b; docs/your_stand.md).

`python -m quad_identification BAG --out config/plant_sim.<name>.yaml` reads the flight
(recording), fits the plant model's parameters by multiple-shooting least squares with the
project's plant kernel (kernels, fit), estimates the sensor noise from the hold, and writes a
plant_sim parameter file and a fit report (cli, report). `flight` flies scenarios on simulated
stands and records them as bags: the rehearsal and the validation where the truth is known.
"""
