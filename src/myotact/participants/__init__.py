"""myotact.participants"""
