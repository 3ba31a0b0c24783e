"""myotact.devices"""
