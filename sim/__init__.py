"""PyBullet: holding a pose (physics.py, hold.py), engine contacts as stability contacts
(engine_contacts.py), and the paper's experiments (tilt.py, table4.py, table5.py,
accuracy.py), each declaring its constants and printing them with the physics settings
(settings.py) in its report (report.py). Import the modules directly; importing the package
loads no simulator."""

__all__: list[str] = []
