"""The vehicle emulator: the mocked MAVLink vehicle (`vehicle`), the firmwares' storage rules it
imitates (`mock_firmware`), its flight model (`flight_sim`) and the link benchmark that runs against
it (`linkbench`). It plays the other end of the wire for tests, benchmarks and `mock-vehicle`; no
ground-side module imports it (import-linter contract "sim", pyproject.toml)."""
