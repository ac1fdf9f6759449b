"""2D discrete element method: disks, PFC linear contacts with rolling resistance, walls."""
from .model import ContactModel, Particles, Walls, disk_mass, THICKNESS
from .simulation import Simulation, Contacts, critical_timestep

__all__ = ["ContactModel", "Particles", "Walls", "disk_mass", "THICKNESS", "Simulation",
           "Contacts", "critical_timestep"]
