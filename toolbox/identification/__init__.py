"""System identification: the sway-yaw model family fitted to trial logs.

``identify(trials, settings) -> IdentificationResult`` fits the family's
structures by output-error least squares, chooses one by the error on trials
left out of the fit, and reports estimates with intervals; ``VehicleModel``
reads and writes the vehicle file; ``compare_model`` replays trials through a
vehicle. See docs/identification.md.
"""
