"""The simulator side of cegis: PyBullet worlds, vehicles, cameras, perception, one episode."""
