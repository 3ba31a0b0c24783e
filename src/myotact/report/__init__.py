"""myotact.report"""
