"""The paper's experiments (section IV) as runnable simulations over the station."""
