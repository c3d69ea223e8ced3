"""Integration tests over real loopback sockets: the mocked vehicle, MAVSDK, real SITL."""
