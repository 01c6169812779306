"""The bound methods of the registry and the constants' routes: closed form, interval, eigenvalue
searches, sampling, trajectory norms."""
