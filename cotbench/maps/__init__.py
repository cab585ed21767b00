"""Maps: CoT costmaps over aerial scans, their files (nav2, GeoTIFF, PNG), and energy-aware
path planning."""
