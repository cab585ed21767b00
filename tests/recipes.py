"""Small recipes the tests share: 80 x 60 images at one frame a second."""

RECORDING = "[recording]\nrate_hz = 1.0\nwidth_px = 80\nheight_px = 60\n"
# the clouds' merge gates (10 mm) need about this resolution to pair descriptors with CoT
PAIRING_RECORDING = "[recording]\nrate_hz = 1.0\nwidth_px = 320\nheight_px = 240\n"


def flat_tripod_walk(name: str, distance_m: float, seed: int = 0) -> str:
    """One tripod walk on flat: seconds to generate."""
    return (f'[dataset]\nname = "{name}"\nseed = {seed}\n{RECORDING}'
            f'[[walk]]\nterrain = "flat"\ndistance_m = {distance_m}\ngait = "tripod"\n')
