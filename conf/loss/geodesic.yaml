name: geodesic
